# First look: the rigid refiner's rounds and weight under the best setting, seed-1 seen.
# Usage: rigid_rounds.py small|smpl SAMPLES WEIGHT:ROUNDS,... [mirror]  (mirror: mirror-averaged on top)
import sys, torch, numpy as np, time
import lart_mini
from lart_mini.pipeline.rigid import RigidRefiner
from data_gen import TripletConfig, make_triplet
from lart_mini.meshes.surface import normal_error_deg
torch.manual_seed(0)
mirror = sys.argv[4:] == ["mirror"]
res, n = sys.argv[1], int(sys.argv[2]); settings = [tuple(float(x) for x in v.split(":")) for v in sys.argv[3].split(",")]
model = lart_mini.load_pretrained(); rd = lart_mini.load_pretrained("rest_driver_small")
out = {v: [] for v in settings}
t0 = time.time()
defaults = RigidRefiner.__init__.__defaults__
for i in range(n):
    s = make_triplet(TripletConfig(split="seen", frames=3, seed=1, target_resolution=res), i)
    gt = torch.tensor(s.ground_truth, dtype=torch.float32); f = torch.tensor(s.target_faces).long()
    for v in settings:
        RigidRefiner.__init__.__defaults__ = (v[0], int(v[1]), defaults[2])
        a = lart_mini.transfer(model, torch.tensor(s.driving), torch.tensor(s.target), target_faces=s.target_faces,
                               via_rest=True, rigid=True, rest_driver=rd, drive_correct=True, driving_faces=s.driving_faces, mirror=mirror)
        out[v].append((lart_mini.pmd(a, gt).item() * 1e4, normal_error_deg(a, gt, f).mean().item()))
RigidRefiner.__init__.__defaults__ = defaults
for v in settings:
    r = np.array(out[v]); print(f"{res} n={n} weight {v[0]:g} rounds {v[1]:g}: PMD {r[:,0].mean():.3f} normals {r[:,1].mean():.2f}")
print(f"{time.time()-t0:.0f} s")
