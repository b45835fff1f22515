# First look: mirror averaging on top of the package's best setting, seed-1 seen (and rest drivers).
import sys, torch, numpy as np, time
import lart_mini
from data_gen import TripletConfig, make_triplet
from lart_mini.meshes.surface import normal_error_deg
torch.manual_seed(0)
res, n = sys.argv[1], int(sys.argv[2])
model = lart_mini.load_pretrained(); rd = lart_mini.load_pretrained("rest_driver_small")
out = {m: [] for m in (False, True)}
t0 = time.time()
for i in range(n):
    s = make_triplet(TripletConfig(split="seen", frames=3, seed=1, target_resolution=res), i)
    gt = torch.tensor(s.ground_truth, dtype=torch.float32); f = torch.tensor(s.target_faces).long()
    for m in out:
        a = lart_mini.transfer(model, torch.tensor(s.driving), torch.tensor(s.target), target_faces=s.target_faces, mirror=m,
                               via_rest=True, rigid=True, rest_driver=rd, drive_correct=True, driving_faces=s.driving_faces)
        out[m].append((lart_mini.pmd(a, gt).item() * 1e4, normal_error_deg(a, gt, f).mean().item()))
a, b = np.array(out[False]), np.array(out[True])
print(f"{res} n={n}: best PMD {a[:,0].mean():.3f} normals {a[:,1].mean():.2f} | + mirror PMD {b[:,0].mean():.3f} normals {b[:,1].mean():.2f} | better on {(b[:,0]<a[:,0]).sum()}")
print(f"{time.time()-t0:.0f} s")
