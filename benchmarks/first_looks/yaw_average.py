# First look: averaging answers over the inputs turned about the vertical axis (test-time augmentation).
import sys, torch, numpy as np, math
import lart_mini
from data_gen import TripletConfig, make_triplet
torch.manual_seed(0)
n = int(sys.argv[1]); sets = [[float(a) for a in v.split(":")] for v in sys.argv[2].split(",")]
model = lart_mini.load_pretrained()
def turn(x, deg):
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    r = torch.tensor([[c, 0, s], [0, 1, 0], [-s, 0, c]], dtype=x.dtype)  # about y (up)
    return x @ r.T
res = {tuple(v): [] for v in sets}
for i in range(n):
    s = make_triplet(TripletConfig(split="seen", frames=3, seed=1), i)
    d, t, gt = (torch.tensor(x, dtype=torch.float32) for x in (s.driving, s.target, s.ground_truth))
    cache = {}
    for v in sets:
        outs = []
        for a in v:
            if a not in cache:
                cache[a] = turn(lart_mini.transfer(model, turn(d, a), turn(t, a)), -a)
            outs.append(cache[a])
        res[tuple(v)].append(lart_mini.pmd(torch.stack(outs).mean(0), gt).item() * 1e4)
for v in sets:
    print(v, f"PMD {np.mean(res[tuple(v)]):.3f}")
