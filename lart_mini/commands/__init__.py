"""What each `lart-mini` command does, one function per command (args: its argparse Namespace).

`lart_mini.cli` parses the command line and turns the errors a user can cause into one
line; these functions do the work, importing what they need when they run, so `lart-mini
--help` stays instant. Each returns the process exit status. By purpose: `models` (generate,
train, evaluate, release, ship), `use` (transfer, demo), `benches` (the benchmarks).
"""
from .benches import bench, bench_data, bench_speed, bench_train
from .models import evaluate, generate, release, ship, train
from .use import demo, transfer

__all__ = ["bench", "bench_data", "bench_speed", "bench_train", "demo", "evaluate", "generate", "release",
           "ship", "train", "transfer"]
