"""``twr-opt size``: which motor — every drive against a duty on each layout, pass or fail with margins."""

from __future__ import annotations

import time

import numpy as np

from ..drive.params import load_drives
from ..ocp.spec import DEFAULT_TRACTION
from ..output.records import route_record
from ..output.sizing_files import check_file_names, sizing_table, write_sizing
from ..path.geometry import paper_path
from ..path.grade_label import grade_label, route_grades
from ..studies.gear_ratio import GEAR_OBJECTIVES, gear_ratio_study
from ..studies.sizing import DUTIES, SizingSettings, size_drives
from ..util.checks import parse_angle, parse_integer, parse_number
from .common import add_command, add_output_options, add_params_option, parse_layouts, prepare, report_written
from .scenario import add_route_option, add_wheel_loads_option, load_route

__all__ = ["register", "run", "parse_grid"]


def parse_grid(flag: str, text: str):
    """``START:STOP:COUNT`` as ``numpy.linspace(START, STOP, COUNT)`` (COUNT >= 2, START < STOP, > 0)."""
    parts = str(text).split(":")
    if len(parts) != 3:
        raise ValueError(f"{flag} must be START:STOP:COUNT, got {text!r}")
    start = parse_number(flag, parts[0], positive=True)
    stop = parse_number(flag, parts[1], positive=True)
    count = parse_integer(flag, parts[2], minimum=2)
    if stop <= start:
        raise ValueError(f"{flag}: STOP must exceed START, got {text!r}")
    return np.linspace(start, stop, count)


def register(sub) -> None:
    parser = add_command(
        sub, "size", run, help="size the drives: DC motor and gearbox files against a duty, per layout",
        description="For every drive file (--drive, repeated, or a folder such as examples/drives/) and "
                    "layout: the minimum time the drive allows along the route (min-time under its "
                    "voltage and peak-current envelope), and its verdict on a duty (the paper's motion, "
                    "that min-time profile, or the min-energy profile at --duration): peak current / "
                    "rating, RMS current / continuous rating, peak voltage / supply, peak motor speed / "
                    "no-load speed, battery energy per run. Every duty is judged against the model's "
                    "assumptions as the other commands judge their motions (no wheel or the caster "
                    f"below {DEFAULT_TRACTION['lift_off']:g} N, the friction each wheel needs within "
                    f"{DEFAULT_TRACTION['friction']:g} or a route segment's own, H within a segment's "
                    "speed limit): a duty that fails is INVALID, with the reasons, "
                    "and passes no drive. Writes summary.json, a CSV and the torque-speed figure per "
                    "drive and layout. Exits with 1, after writing, if a duty is INVALID or no drive "
                    "passes on every layout asked.")
    parser.add_argument("--drive", action="append", metavar="FILE|DIR", required=True,
                        help="a drive file (.toml, [drive] table) or a folder of them; repeat for several")
    parser.add_argument("--layout", default="both", metavar="dragging|propelling|both",
                        help="layout(s) (default both)")
    parser.add_argument("--duty", default="paper", metavar="|".join(DUTIES),
                        help="the motion judged: the paper's (default), the drive's min-time, or min-energy")
    parser.add_argument("--duration", metavar="S", default=None,
                        help="T of the min-energy duty, and of the min-energy gear objective (s; default "
                             "the paper motion's duration); only with --duty min-energy or "
                             "--gear-objective min-energy")
    parser.add_argument("--gamma", metavar="RAD", default=None,
                        help="inclination of the motion plane (rad; 'pi/24' accepted; default pi/24; "
                             "none with a route that grades every segment)")
    parser.add_argument("--intervals", metavar="N", default="100",
                        help="collocation intervals of the optimal profiles (default 100)")
    parser.add_argument("--track-offset", dest="track_offset", metavar="M", default=None,
                        help="distance d from A to the tracked point H (m; default l5)")
    parser.add_argument("--gear-ratio", dest="gear_ratio", metavar="START:STOP:COUNT", default=None,
                        help="also vary each drive's gear ratio over this grid and find the best ratio "
                             "per layout (gear_ratio.csv, gear_ratio.png, summary.json 'gear_ratio')")
    parser.add_argument("--gear-objective", dest="gear_objective", default=None,
                        metavar="min-time|min-energy",
                        help="what the best gear ratio of --gear-ratio minimises (default min-time; "
                             "min-energy at --duration); only with --gear-ratio")
    add_route_option(parser)
    add_wheel_loads_option(parser, "dynamic")
    add_params_option(parser)
    add_output_options(parser, "results/size")


def run(args) -> int:
    clock = time.perf_counter()
    duty = args.duty.strip().lower()
    if duty not in DUTIES:
        raise ValueError(f"--duty must be one of {', '.join(DUTIES)}, got {args.duty!r}")
    track_offset = parse_number("--track-offset", args.track_offset, positive=True, required=False)
    duration = parse_number("--duration", args.duration, positive=True, required=False)
    gear_objective = _gear_objective(args)
    if duration is not None and duty != "min-energy" and gear_objective != "min-energy":
        raise ValueError(f"--duration sets T of the min-energy duty or gear objective: it has no effect "
                         f"with --duty {duty}" + ("" if args.gear_ratio is None else
                                                  f" and --gear-objective {gear_objective}"))
    drives = load_drives(args.drive)
    out_dir, params, progress = prepare(args, "size")
    route = load_route(args.route, track_offset or params.l5, paper_path(), args.route_tolerance)
    grades = route_grades(route)
    if grades is not None and args.gamma is not None:
        raise ValueError("--gamma: the route sets the grade of every segment; it applies nowhere")
    gamma = grades[0] if grades is not None else parse_angle("--gamma", args.gamma or "pi/24")
    settings = SizingSettings(duty=duty, gamma=gamma, duration=duration,
                              layouts=parse_layouts(args.layout),
                              intervals=parse_integer("--intervals", args.intervals, minimum=2),
                              track_offset=track_offset, wheel_loads=args.wheel_loads)
    check_file_names([d.name for d in drives], settings.layouts[0].value)
    ratios = None if args.gear_ratio is None else parse_grid("--gear-ratio", args.gear_ratio)
    progress(f"{len(drives)} drive(s) x {len(settings.layouts)} layout(s), {duty} duty, "
             + grade_label(settings.gamma, grades)
             + f", wheel loads {settings.wheel_loads}")
    records = size_drives(params, drives, route, settings, progress)
    studies = [gear_ratio_study(params, route, layout, drive, ratios, gear_objective, settings.gamma,
                                settings.duration, settings.intervals, track_offset, progress=progress)
               for drive in drives for layout in settings.layouts] if ratios is not None else None
    written = write_sizing(params, settings, route_record(route), records, out_dir,
                           figures=not args.no_figures, gear_studies=studies, grades=grades)
    every_layout = [d.name for d in drives if all(r.passed for r in records if r.drive.name == d.name)]
    invalid = sum(r.invalid for r in records)
    report_written(progress, written, out_dir, clock,
                   ("" if every_layout else "; no drive passes on every layout")
                   + (f"; {invalid} record(s) with an INVALID duty" if invalid else ""))
    print(sizing_table(records))
    for r in records:
        if r.invalid:
            print(f"{r.layout.value}, {r.drive.name}: {r.reason}")
    for s in studies or ():
        edge = " at the edge of the ratios that solved (beyond it, the grid ends or the drive fails)" \
            if s.best_at_edge else ""
        verdict = "" if s.best_valid else "; INVALID: " + "; ".join(
            [f.message for f in s.best.verdict.findings] if s.best and s.best.success
            else [s.best.message if s.best else "no ratio of the grid carries the robot"])
        print(f"best gear ratio, {s.layout.value}, {s.drive.name}: n = {s.best_ratio:.4g} "
              f"({s.objective} {s.best_value:.6g} {s.unit}, N = {s.best.intervals if s.best else '-'}){edge}"
              f"{verdict}")
    print("passes on every layout: " + (", ".join(every_layout) if every_layout else "none"))
    valid = not any(r.invalid for r in records)
    return 0 if valid and every_layout and all(s.best_valid for s in studies or ()) else 1


def _gear_objective(args) -> str | None:
    """``--gear-objective`` checked (``min-time`` by default with ``--gear-ratio``; None without:
    it applies to nothing else)."""
    if args.gear_objective is None:
        return None if args.gear_ratio is None else "min-time"
    if args.gear_ratio is None:
        raise ValueError("--gear-objective applies to the gear-ratio study only: give --gear-ratio too")
    objective = args.gear_objective.strip().lower()
    if objective not in GEAR_OBJECTIVES:
        raise ValueError(f"--gear-objective must be one of {', '.join(GEAR_OBJECTIVES)}, "
                         f"got {args.gear_objective!r}")
    return objective
