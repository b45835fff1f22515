"""Does smoothing the output help the surface? Laplacian and Taubin smoothing of the offsets.

For 32 seen samples, the shipped model's output offsets (output - target, per frame) are
smoothed over the target mesh's 1-rings (k steps of x += lam * (mean of neighbours - x),
Taubin adding a mu step), and PMD (x 1e-4), the face-normal error (degrees) and the edge
distortion are printed for each setting. Run: python benchmarks/offset_smoothing.py [seen]
(about 30 s on one core). The README quotes its result for lart_small_v4 (pass the
checkpoint name as a second argument: lart_small_v4.pt).
"""
import torch, numpy as np, sys
torch.set_num_threads(1)
from lart_mini import load_pretrained
from data_gen.dataset import TripletConfig, TripletDataset
from lart_mini.meshes.surface import normal_error_deg, edge_distortion
from lart_mini.network.losses import pmd
from lart_mini.network.edges import directed_edges
split = sys.argv[1] if len(sys.argv) > 1 else "seen"
model = load_pretrained(sys.argv[2] if len(sys.argv) > 2 else "lart_small.pt"); model.eval()
ds = TripletDataset(TripletConfig(split=split, frames=3, driving_resolution="small", target_resolution="small", length=32, seed=0))
def smoother(faces, N):
    src, dst = (e.reshape(-1) for e in directed_edges(faces))
    deg = torch.zeros(N).index_add_(0, src, torch.ones(len(src))).clamp_min(1)
    def lap(v):  # (T,N,3) -> mean of neighbours - v
        s = torch.zeros_like(v).index_add_(1, src, v[:, dst])
        return s / deg[None, :, None] - v
    return lap
settings = [("none", 0, 0, 0)] + [(f"lap{k}", k, 0.5, 0.0) for k in (1, 2, 4)] + [(f"taubin{k}", k, 0.5, -0.53) for k in (2, 4, 8, 16)]
res = {s[0]: [] for s in settings}
with torch.no_grad():
    for i in range(32):
        t = TripletDataset.tensors(ds.triplet(i))
        d, tg, gt, f = t["driving"], t["target"], t["ground_truth"], t["target_faces"]
        pred = model(d[None], tg[None])[0]
        lap = smoother(f, tg.shape[0])
        for name, k, lam, mu in settings:
            disp = pred - tg[None]
            for _ in range(k):
                disp = disp + lam * lap(disp)
                if mu: disp = disp + mu * lap(disp)
            p = tg[None] + disp
            res[name].append((float(pmd(p, gt)) * 1e4, float(normal_error_deg(p, gt, f).mean()), float(edge_distortion(p, gt, f).mean())))
for name, r in res.items():
    r = np.array(r); print(split, name, np.round(r.mean(0), 3))
