"""``vsl bench``: the rerunnable benchmarks."""

from __future__ import annotations

import argparse
import time

from vsl.cli import checks as check
from vsl.cli import gate as paths
from vsl.cli.learning import _write_json


def cmd_bench(args: argparse.Namespace) -> int:
    import sim.experiments.bench as bench
    from sim.process import tune_for_episodes

    tune_for_episodes()
    t0 = time.perf_counter()
    if args.what == "planning":  # Hanoi of 3 to 8 disks, from the PDDL files to a validated plan
        from sim.experiments.bench_planning import run as planning

        rows = planning(timeout=args.timeout)
        result = [{"disks": r.disks, "emit_s": r.emit_seconds, "plans": [{"planner": x.planner, "status": x.status.value,
                   "length": x.length, "seconds": x.seconds} for x in r.results]} for r in rows]
    elif args.what == "strips":  # the planning competitions' STRIPS problems through vsl plan's library path
        from symbolic.bench_strips import DEFAULT_FOLDER
        from symbolic.bench_strips import run as strips

        rows = strips(args.folder or DEFAULT_FOLDER, args.planner, None if args.optimal == "none" else args.optimal,
                      args.timeout, only=args.domain)
        result = [{"domain": r.problem.domain, "problem": r.problem.name, "validated": r.validated} for r in rows]
    elif args.what == "perception":
        result = bench.perception(seeds=args.seeds, variant=args.variant, mode=args.mode)
    elif args.what == "cutting":  # a long generated film cut in a fresh process: frames a second, peak memory
        from sim.experiments.bench_cutting import run as cutting

        w, h = args.resolution or (1280, 960)
        result = cutting(minutes=args.minutes, size=(w, h), film=args.film)
        print(f"cut a {args.minutes:g}-minute {w}x{h} film ({result['frames']} frames, {result['film_mb_on_disk']:.0f} MB "
              f"as mp4, {result['film_in_memory_mb']:.0f} MB decoded): {result['fps_read_and_cut']:.0f} frames a second "
              f"read and cut ({result['fps_read_and_cut_per_cpu_second']:.0f} per second of CPU), "
              f"{result['fps_cut_alone']:.0f} cut alone; peak memory {result['peak_rss_mb']:.0f} MB, "
              f"{result['most_rss_while_cutting_mb']:.0f} MB at most while cutting (after the imports "
              f"{result['idle_rss_mb']:.0f} MB); {result['operations_found']} operations found of "
              f"{result['drawn']['operations']} drawn")
    elif args.what == "command":  # vsl plan as a whole command, beside another checkout's and pyperplan's
        from sim.experiments.bench_command import run as command

        result = command(against=args.against, repeats=args.repeats or 5, disks=args.disks, planner=args.planner)
    elif args.what == "episode":  # one Hanoi episode per mode, each in a fresh process: where the time goes
        result = bench.episode(seed=args.seed, repeats=args.repeats or 1, against=args.against,
                               warm=args.warm)
    else:
        result = bench.arm(trials=args.trials, seed=args.seed)
    print(f"bench {args.what}: {time.perf_counter() - t0:.0f} s of wall time")
    if args.json:
        _write_json(args.json, result, args)
    return 0


def register(sub) -> None:
    """Add this module's verbs to the parser's subcommands."""
    p = check.verb(sub, "bench", "rerunnable benchmarks: the arm, perception, an episode, planning, cutting a film")
    p.add_argument("what", choices=["arm", "perception", "episode", "planning", "strips", "cutting", "command"])
    arm, perception, episode = {"what": ("arm",)}, {"what": ("perception",)}, {"what": ("episode",)}
    strips, timed = {"what": ("strips",)}, {"what": ("planning", "strips")}
    cutting, command = {"what": ("cutting",)}, {"what": ("command",)}
    compared = {"what": ("episode", "command")}
    p.add_argument("--trials", type=check.count, default=50, only=arm, help="arm: pick-and-place trials (default 50)")
    p.add_argument("--seeds", type=check.count, default=5, only=perception,
                   help="perception: seeds per task and world size (default 5)")
    p.add_argument("--seed", type=check.seed, default=0, only={"what": ("arm", "episode")},
                   help="arm: random seed; episode: the episode's (default 0)")
    p.add_argument("--variant", default="standard", only=perception, help="perception: the variant of every "
                   "episode (default standard; colour-only: no depth)")
    p.add_argument("--mode", choices=["direct", "symbolic"], default="direct", only=perception,
                   help="perception: the reproductions' mode (default direct)")
    p.add_argument("--against", type=paths.checkout, only=compared, help="episode, command: another checkout of the "
                   "code (e.g. a git worktree of an earlier version), each run on it right before this one, for a "
                   "side-by-side ratio")
    p.add_argument("--repeats", type=check.count, only=compared,
                   help="episode: episodes per mode (and code) (default 1); command: runs of each command (default 5)")
    p.add_argument("--disks", type=check.count, default=3, only=command, help="command: disks of the Hanoi files "
                   "(default 3)")
    p.add_argument("--warm", action="store_true", only=episode, help="episode: time each episode after an untimed "
                   "one in the same process, as a study's worker runs its later episodes (what a process builds once "
                   "left out)")
    p.add_argument("--folder", type=paths.domains, only=strips, help="strips: domain folders with domain.pddl and "
                   "pNN.pddl (default: the competition problems in tests/data/ipc)")
    p.add_argument("--planner", default="fast-downward", only={"what": ("strips", "command")}, help="strips, command: the planner (default "
                   "fast-downward)")
    p.add_argument("--optimal", default="fast-downward-opt", only=strips, help="strips: an optimal planner to "
                   "compare lengths with, or none (default fast-downward-opt)")
    p.add_argument("--domain", action="append", default=[], only=strips, help="strips: only this domain "
                   "(repeatable)")
    p.add_argument("--timeout", type=check.seconds, default=30.0, only=timed, help="planning, strips: seconds per "
                   "planner call (default 30)")
    p.add_argument("--minutes", type=check.seconds, default=10.0, only=cutting, help="cutting: the film's length "
                   "(default 10)")
    p.add_argument("--resolution", type=check.resolution, only=cutting, help="cutting: the film's WxH (default "
                   "1280x960)")
    p.add_argument("--film", type=paths.film_out, only=cutting, help="cutting: write the film here and keep it "
                   "(default: a temporary file, removed after)")
    p.add_argument("--json", type=paths.json_out, help="write the measurements here")
    p.set_defaults(func=cmd_bench)
