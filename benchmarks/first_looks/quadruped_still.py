# Where the quadruped's error lies: per sample, the answer's error with the driving motion replaced by
# its first frame held still (the identity floor: the target itself should come back), against the real answer.
import torch, numpy as np
import lart_mini
from data_gen import TripletConfig, make_triplet
torch.manual_seed(0)
model = lart_mini.load_pretrained("quadruped_small")
for split in ("seen", "unseen"):
    rows = []
    for i in range(24):
        s = make_triplet(TripletConfig(split=split, frames=3, seed=1, domain="quadruped"), i)
        d, t, gt = torch.tensor(s.driving), torch.tensor(s.target), torch.tensor(s.ground_truth)
        a = lart_mini.transfer(model, d, t)
        # the driving body's own first frame held still -> the truth is the target posed as the driving's frame 0 = gt[0]
        still = lart_mini.transfer(model, d[:1].repeat(3, 1, 1), t)
        nomo = lart_mini.pmd(t[None].expand_as(gt), gt).item()
        rows.append((lart_mini.pmd(a, gt).item(), lart_mini.pmd(still, gt[:1].expand_as(gt)).item(), nomo,
                     lart_mini.pmd(a[:1], gt[:1]).item(), s.info["family"], s.info["target_at_rest"]))
    e = np.array([r[:4] for r in rows]) * 1e4
    print(split, "answer %.2f | still frame-0 %.2f | no motion %.2f | answer frame 0 %.2f" % tuple(e.mean(0)))
    for fam in sorted({r[4] for r in rows}):
        k = [j for j, r in enumerate(rows) if r[4] == fam]
        print("   ", fam, len(k), "answer %.2f still %.2f nomo %.2f" % tuple(e[k, :3].mean(0)))
