"""What precedes the falls of a gait on rough ground: its episodes read step by step.

Walks the episodes of `walktune robustness` (the same draws: episode i of
--seed, from the walking start, the same pinned kernels, so the same steps
and the same ends) one after the other in this process, and prints for
every episode that failed the median step of its walk (the steps after the
first two and before the last four) and its last --last steps
(`walktune.robustness.precursors.StepRow`: the time the stance and the
swing leg's hip spend at the profile's torque limit, the most of a knee or
ankle, the swing toe's clearance over the ground, the step length, the
torso pitch range and the speed), and how long the robot went without a
step before the end (a gait that stands still in double support inside a
100 s rollout of the chain is only caught at the rollout's end). A step
that a rollout's end cuts is two rows, one in each rollout (the second one
begins at the next landing).

    python bench/fall_precursors.py [--gains robot_v0.81] [--robot human_scale]
        [--terrain rough:sigma=0.01,corr=0.2] [--episodes 12] [--max-steps 300] [--seed 7] [--last 4]
"""
from __future__ import annotations

import argparse
import math
import statistics

import walktune
from walktune.config import resolve_gains_path
from walktune.robot import load_robot
from walktune.robustness.episodes import make_episodes
from walktune.robustness.precursors import StepRow, episode_terrain, step_rows, walk_recorded
from walktune.sim.landings import foot_of, landings

_COLUMNS = ("t", "foot", "duration", "stance_hip_at_limit", "swing_hip_at_limit", "knee_ankle_at_limit",
            "clearance", "step_length", "torso_min", "torso_max", "speed")
_HEAD = "      t  foot    dur  hip_st  hip_sw  kn/ank  clear_mm  step_m  th_min  th_max   v_m/s"


def _line(row: StepRow | dict[str, float], label: str = "") -> str:
    r = row if isinstance(row, dict) else {c: getattr(row, c) for c in _COLUMNS}
    t = f"{r['t']:7.2f}" if isinstance(r.get("t"), float) else f"{label:>7}"
    foot = str(r.get("foot", "-"))
    return (f"{t}  {foot:>4}  {r['duration']:5.2f}  {r['stance_hip_at_limit']:6.3f}  {r['swing_hip_at_limit']:6.3f}"
            f"  {r['knee_ankle_at_limit']:6.3f}  {1000 * r['clearance']:8.1f}  {r['step_length']:6.3f}"
            f"  {r['torso_min']:6.1f}  {r['torso_max']:6.1f}  {r['speed']:6.3f}")


def _median(rows: list[StepRow]) -> dict[str, float]:
    out: dict[str, float] = {}
    for c in _COLUMNS[2:]:
        vals = [float(getattr(r, c)) for r in rows if math.isfinite(float(getattr(r, c)))]
        out[c] = statistics.median(vals) if vals else math.nan
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--gains", default="robot_v0.81")
    ap.add_argument("--robot", default="human_scale")
    ap.add_argument("--terrain", default="rough:sigma=0.01,corr=0.2")
    ap.add_argument("--episodes", type=int, default=12)
    ap.add_argument("--max-steps", type=int, default=300)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--last", type=int, default=4, help="steps printed before each end (default: 4)")
    args = ap.parse_args()

    gains = walktune.Gains.from_yaml(resolve_gains_path(args.gains))
    robot = load_robot(args.robot)
    biped = walktune.Biped.default()
    episodes = make_episodes(gains=gains, initial="fig4", episodes=args.episodes, max_steps=args.max_steps,
                             seed=args.seed, terrain=args.terrain, robot=args.robot)
    print(f"{args.gains} on {args.terrain}, robot {args.robot}, seed {args.seed}: {args.episodes} episodes of at most"
          f" {args.max_steps} steps (times in s of the episode; hip_st / hip_sw / kn/ank: s at the torque limit)")
    for ep in episodes:
        result, kept = walk_recorded(ep)
        terrain = episode_terrain(ep)
        rows: list[StepRow] = []
        last: str | None = None
        for t0, res in kept:
            for r in step_rows(res, biped=biped, robot=robot, terrain=terrain, start=last):
                rows.append(StepRow(**{**{c: getattr(r, c) for c in _COLUMNS}, "t": t0 + r.t}))
            lands = landings(res.events, start=last)
            last = foot_of(lands[-1]) if lands else last
        if not result.fell:
            print(f"episode {ep.index}: {result.steps} steps, censored")
            continue
        still = result.t_end - rows[-1].t if rows else math.nan
        print(f"episode {ep.index}: {result.steps} steps, {result.cause} at {result.t_end:.2f} s;"
              f" last landing {still:.2f} s before the end")
        print(_HEAD)
        if len(rows) > 6:
            print(_line(_median(rows[2:-4]), "median"))
        for r in rows[-args.last:]:
            print(_line(r))


if __name__ == "__main__":
    main()
