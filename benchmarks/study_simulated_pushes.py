"""
Study which ranked pushes seat the part in time-resolved simulation.

For each shipped scenario with a boundary, with and without
``push_region.require_stability``, the planner checks its ranked pushes in the
multi-step simulator (``push_region.simulate_substeps``, a constant force
over h).  MuJoCo's view of the same pushes: ``study_engine_agreement.py``.
Prints the counts and the planning time with the machine and date.  Run with
``.venv/bin/python benchmarks/study_simulated_pushes.py`` (about a minute).
"""

import datetime
import os
from pathlib import Path
import platform
import time

from seating_planner.planner import Planner
from seating_planner.scenario import scenario_from_dict
import yaml

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ('curved_bspline', 'l_bracket', 'rectangle_fixels')
SUBSTEPS = 100


def main() -> None:
    """Print the counts."""
    print(f'# simulated pushes, {datetime.datetime.now().isoformat(timespec="seconds")}, '
          f'{platform.machine()} {os.cpu_count()} cores, Python {platform.python_version()}; '
          f'multi-step N = {SUBSTEPS}, constant push, magnitudes 1, 2, 4 x recommended')
    for name in SCENARIOS:
        for stability in (False, True):
            data = yaml.safe_load((ROOT / 'config' / 'scenarios' / f'{name}.yaml').read_text())
            data['push_region'].update(require_stability=stability,
                                       simulate_substeps=SUBSTEPS)
            scenario = scenario_from_dict(data)
            start = time.perf_counter()
            result = Planner().plan(scenario)
            elapsed = time.perf_counter() - start
            seats = [p for p in result.push_points if p.simulated == 'seats']
            print(f'{name:<17} {"stable" if stability else "seating":<8} '
                  f'{result.status:<15} multi-step seats {len(seats):2d}/'
                  f'{len(result.push_points):2d}; '
                  f'plan {elapsed:.2f} s')


if __name__ == '__main__':
    main()
