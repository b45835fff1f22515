# Normal-error floor of the rigid refiner: refine the ground truth itself; and the package's answer.
import sys, torch, numpy as np
import lart_mini
from data_gen import TripletConfig, make_triplet
from lart_mini.pipeline.rigid import RigidRefiner
from lart_mini.meshes.surface import normal_error_deg
torch.manual_seed(0)
res, n = sys.argv[1], int(sys.argv[2])
model = lart_mini.load_pretrained(); rd = lart_mini.load_pretrained("rest_driver_small")
rows = []
for i in range(n):
    s = make_triplet(TripletConfig(split="seen", frames=3, seed=1, target_resolution=res), i)
    gt = torch.tensor(s.ground_truth, dtype=torch.float32); f = torch.tensor(s.target_faces).long()
    ref = RigidRefiner(s.target, s.target_faces)
    gt_ref = ref(gt)
    ans = lart_mini.transfer(model, torch.tensor(s.driving), torch.tensor(s.target), target_faces=s.target_faces,
                             via_rest=True, rigid=True, rest_driver=rd, drive_correct=True, driving_faces=s.driving_faces)
    raw = lart_mini.transfer(model, torch.tensor(s.driving), torch.tensor(s.target), target_faces=s.target_faces,
                             via_rest=True, rigid=False, rest_driver=rd, drive_correct=True, driving_faces=s.driving_faces)
    r40 = RigidRefiner(s.target, s.target_faces, iterations=60)(raw)
    row = [normal_error_deg(x, gt, f).mean().item() for x in (gt_ref, ans, raw, r40)]
    row += [lart_mini.pmd(x, gt).item()*1e4 for x in (gt_ref, ans, raw, r40)]
    rows.append(row)
rows = np.array(rows)
print(res, n, "normals: GT refined %.2f | package %.2f | unrefined %.2f | raw refined 60 rounds %.2f" % tuple(rows[:, :4].mean(0)))
print(res, n, "PMD:     GT refined %.3f | package %.3f | unrefined %.3f | raw refined 60 rounds %.3f" % tuple(rows[:, 4:].mean(0)))
