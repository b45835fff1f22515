# First look: test-time training on the driving body's self-transfer (plain transfer), seed-1 seen.
import sys, copy, time, torch, numpy as np
import lart_mini
from data_gen import TripletConfig, make_triplet
from lart_mini.network.losses import pmd, edge_loss
torch.manual_seed(0)
split, n, steps_list, lr = sys.argv[1], int(sys.argv[2]), [int(v) for v in sys.argv[3].split(",")], float(sys.argv[4])
edge_w = float(sys.argv[5]) if len(sys.argv) > 5 else 0.0
base = lart_mini.load_pretrained()
res = {k: [] for k in steps_list}
t0 = time.time()
for i in range(n):
    s = make_triplet(TripletConfig(split=split, frames=3, seed=1), i)
    d, t, gt = (torch.tensor(x, dtype=torch.float32) for x in (s.driving, s.target, s.ground_truth))
    df = torch.tensor(s.driving_faces).long()[None]
    model = copy.deepcopy(base); model.train(False)
    opt = torch.optim.Adam(model.parameters(), lr=lr)
    done = 0
    for k in sorted(steps_list):
        while done < k:
            pred = model(d[None], d[None, 0])
            loss = pmd(pred, d[None])
            if edge_w:
                loss = loss + edge_w * edge_loss(model(d[None], t[None]), t[None], torch.tensor(s.target_faces).long()[None])
            opt.zero_grad(); loss.backward(); opt.step(); done += 1
        with torch.no_grad():
            a = lart_mini.transfer(model, d, t)
        res[k].append(lart_mini.pmd(a, gt).item() * 1e4)
for k in steps_list:
    r = np.array(res[k]); print(f"{split} n={n} lr {lr:g} edge {edge_w:g} steps {k}: PMD {r.mean():.3f}  better than 0 on {(r < np.array(res[steps_list[0]])).sum()}")
print(f"{time.time()-t0:.0f} s")
