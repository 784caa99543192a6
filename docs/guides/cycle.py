"""Plan a whole pick-and-place cycle: stops, pass points, straight approach and retreat lines."""

import tempfile

from aubo_env.cycle import Cycle
from optimizers import plan_cycle
from optimizers.report import write_cycle_outputs

cycle = Cycle.load("examples/cycle.yaml")
print(len(cycle.points), len(cycle.legs), cycle.closed, cycle.dwell_s)  # -> 5 3 True 0.6
print([p.kind for p in cycle.points])  # -> ['stop', 'pass', 'stop', 'pass', 'stop']
print([round(b, 4) for b in cycle.bounds()])  # -> [1.3226, 1.4661, 0.9326]

# A small budget for the guide; the default is 10,010 episodes a leg.
p = plan_cycle(cycle, budget=1_500, seed=0, progress=False)
print(f"{p.output.duration:.4f} s a cycle, {p.evaluations} episodes")  # -> 5.3712 s a cycle, 407 episodes
print([round(t, 4) for t in p.output.leg_durations])  # -> [1.7566, 1.8696, 1.145]

files = write_cycle_outputs(p, tempfile.mkdtemp(), plots=False)
print([f.name for f in files])  # -> ['result.json', 'trajectory.csv', 'trajectory.json']
