"""Write the scenario files of the shipped suites (``default/`` and ``smoke/``).

The files are plain scenario TOML (see ``lfd_ds.experiments.scenarios``); this script only
saves typing them. Run it from anywhere: ``python scenarios/suites/make_suites.py``.
Each family has several levels; every scenario starts like ``short``: the robot retreats from
its start box, and (in most) a person guides it to reach-left at about 5.5 s.

``python scenarios/suites/make_suites.py --control commit=let-go --out DIR`` writes instead the
default suite with that ``[control]`` key set in every file, into ``DIR`` (the let-go campaign of
docs/guards.md, "Offering a task before committing to it"). ``--control`` may be given more than
once; a number, true or false is written as such (``--control fit_angle=25``, ``--control
probe=true``). ``--only NAME,NAME`` writes only those scenarios.
"""

from __future__ import annotations

import argparse
from pathlib import Path

HERE = Path(__file__).resolve().parent

BASE = """duration = {duration}
start = [0.10, -0.50, 0.18]
task = "retreat"
tasks = ["retreat", "reach-left", "reach-right"]
seed_variation = true

[variation]
start = [0.08, 0.03, 0.03]
guidance_start = 0.3
{variation}"""

GUIDE = """
[[guidance]]
start = {start}
goal = {goal}
{extra}"""


def guide(start=5.5, goal='"reach-left"', **extra) -> str:
    lines = "".join(f"{k} = {v}\n" for k, v in extra.items())
    return GUIDE.format(start=start, goal=goal, extra=lines)


def disturbance(**kw) -> str:
    return "\n[[disturbance]]\n" + "".join(f"{k} = {v}\n" for k, v in kw.items())


def table(name: str, **kw) -> str:
    return f"\n[{name}]\n" + "".join(f"{k} = {v}\n" for k, v in kw.items())


def scenario(
    name, family, level, description, duration=14.0, body="", expect=None, variation: str = ""
) -> tuple[str, str]:
    text = (
        f'# {description}\nname = "{name}"\ndescription = "{description}"\nfamily = "{family}"\n'
        f'level = "{level}"\n' + BASE.format(duration=duration, variation=variation) + body
    )
    if expect:
        text += table("expect", **expect)
    return name, text


def default_suite() -> list[tuple[str, str]]:
    out = []
    add = out.append
    task = {"tasks": '["reach-left"]'}
    # -- people ------------------------------------------------------------------------------
    for f in (5, 8):
        add(
            scenario(
                f"people-weak-{f}N",
                "people: weak",
                f"{f} N",
                f"a weak person (at most {f} N) guides the robot to reach-left",
                16.0,
                guide(profile='"weak"', max_force=float(f)),
                task,
            )
        )
    add(
        scenario(
            "people-strong",
            "people: strong",
            "30-40 N",
            "a strong person (30-40 N) guides to reach-left",
            14.0,
            guide(profile='"strong"'),
            task,
        )
    )
    add(
        scenario(
            "people-hesitant",
            "people: hesitant",
            "bursts",
            "a hesitant person pushes in bursts to reach-left",
            18.0,
            guide(profile='"hesitant"'),
            task,
        )
    )
    add(
        scenario(
            "people-oscillatory",
            "people: oscillatory",
            "6 N at 2.5 Hz",
            "an oscillatory hand (6 N push-pull at 2.5 Hz) guides to reach-left",
            14.0,
            guide(profile='"oscillatory"'),
            task,
        )
    )
    add(
        scenario(
            "people-conflicting",
            "people: conflicting",
            "0.8 s off by 90 deg",
            "a person first heads 90 degrees off for 0.8 s, then guides to reach-left",
            16.0,
            guide(profile='"conflicting"'),
            task,
        )
    )
    for level, point in (
        ("between the tasks", "[0.0, -0.45, 0.25]"),
        ("left, mid-height", "[-0.15, -0.40, 0.30]"),
        ("right, low", "[0.12, -0.55, 0.22]"),
        ("5 cm from reach-left", "[-0.17, -0.50, 0.18]"),
    ):
        slug = level.replace(" ", "-").replace(",", "")
        add(
            scenario(
                f"people-offtask-{slug}",
                "people: goal is no task",
                level,
                f"a person guides the tool to {point}, a point that is no task ({level})",
                16.0,
                guide(goal=point, release='"goal"'),
                {"tasks": "[]"},
            )
        )
    for t in (0.6, 1.2):
        add(
            scenario(
                f"people-abrupt-{t:.1f}s",
                "people: abrupt let-go",
                f"{t} s",
                f"a person guides toward reach-left and lets go abruptly after {t} s",
                14.0,
                guide(release=t),
                # nobody says where the robot should end after an abrupt let-go (finish the task it
                # recognised, or hold): only the safety targets are checked
                {"tasks": "false", "goal_error_m": "false", "final_error_m": "false"},
            )
        )
    add(
        scenario(
            "people-never-hands-over",
            "people: never hands over",
            "to the goal",
            "a person pushes all the way to reach-left and never hands over",
            16.0,
            guide(release='"goal"'),
            task,
        )
    )
    # -- disturbances while moving and at rest -----------------------------------------------------
    none = {"tasks": "[]"}
    for ms, when in ((10, "moving"), (20, "rest")):
        t0, t1 = (0.4, 2.4) if when == "moving" else (5.0, 8.0)
        add(
            scenario(
                f"dist-impacts-{ms}ms-{when}",
                "disturbance: impacts",
                f"{ms} ms at {when}",
                f"trains of 40-60 N impacts of {ms} ms while the robot is at {when}",
                10.0,
                disturbance(kind='"impact"', start=t0, end=t1, rate=2.0, magnitude=55.0, duration=ms / 1000),
                none,
            )
        )
    for ms in (100, 200, 400):
        for when in ("moving", "rest"):
            t0 = 0.8 if when == "moving" else 5.0
            add(
                scenario(
                    f"dist-shove-{ms}ms-{when}",
                    "disturbance: shoves",
                    f"{ms} ms at {when}",
                    f"a 40 N shove of {ms} ms while the robot is at {when}",
                    9.0,
                    disturbance(kind='"shove"', start=t0, magnitude=40.0, duration=ms / 1000),
                    none,
                )
            )
    for amp in (6.0, 10.0):
        add(
            scenario(
                f"dist-vibration-{amp:.0f}N",
                "disturbance: vibration",
                f"{amp:.0f} N, 10-25 Hz",
                f"vibration of {amp:.0f} N at 10-25 Hz while moving and at rest",
                10.0,
                disturbance(kind='"vibration"', start=0.5, end=8.0, magnitude=amp, frequency=15.0),
                none,
                variation="vibration_frequency = [10.0, 25.0]\n",
            )
        )
    for f, amp in ((0.2, 10.0), (0.3, 8.0), (0.5, 10.0), (1.0, 10.0)):
        add(
            scenario(
                f"dist-wobble-{f:.1f}Hz",
                "disturbance: slow wobble",
                f"{amp:.0f} N at {f} Hz",
                f"a cable-like wobble of {amp:.0f} N at {f} Hz at rest",
                14.0,
                disturbance(kind='"wobble"', start=4.5, end=12.5, magnitude=amp, frequency=f),
                none,
            )
        )
    add(
        scenario(
            "dist-force-noise",
            "disturbance: random force",
            "3 N RMS, 10 Hz",
            "band-limited random force of 3 N RMS on the tool, moving and at rest",
            10.0,
            disturbance(kind='"noise"', start=0.5, end=9.0, magnitude=3.0, frequency=10.0),
            none,
        )
    )
    # -- sensor ------------------------------------------------------------------------------
    for n in (1.0, 2.0):
        add(
            scenario(
                f"sensor-noise-{n:.0f}N",
                "sensor: noise",
                f"{n:.0f} N RMS",
                f"F/T noise of {n:.0f} N RMS per axis; a guidance to reach-left",
                14.0,
                guide() + table("sensor", noise=n),
                task,
            )
        )
    for level, vec in (
        ("2 N +x", "[2.0, 0.0, 0.0]"),
        ("5 N -y", "[0.0, -5.0, 0.0]"),
        ("5 N diagonal", "[2.9, 2.9, -2.9]"),
        ("8 N +z", "[0.0, 0.0, 8.0]"),
        ("8 N -x", "[-8.0, 0.0, 0.0]"),
    ):
        slug = level.replace(" ", "").replace("+", "p").replace("-", "m")
        add(
            scenario(
                f"sensor-bias-{slug}",
                "sensor: constant bias",
                level,
                f"a constant F/T offset of {level}; a guidance to reach-left",
                14.0,
                guide() + table("sensor", bias=vec),
                task,
            )
        )
    for rate, vec in (
        (0.02, "[0.02, 0.0, 0.0]"),
        (0.05, "[0.0, 0.035, 0.035]"),
        (0.1, "[-0.06, 0.06, 0.05]"),
    ):
        add(
            scenario(
                f"sensor-drift-{rate:.2f}",
                "sensor: drifting bias",
                f"{rate} N/s",
                f"an F/T offset drifting at {rate} N/s; a guidance to reach-left at 12 s",
                30.0,
                guide(start=12.0) + table("sensor", drift=vec),
                task,
            )
        )
    for level, vec in (
        ("3 N +x", "[3.0, 0.0, 0.0]"),
        ("5 N -y", "[0.0, -5.0, 0.0]"),
        ("8 N diagonal", "[4.6, 4.6, -4.6]"),
    ):
        slug = level.replace(" ", "").replace("+", "p").replace("-", "m")
        add(
            scenario(
                f"sensor-step-{slug}",
                "sensor: offset step",
                level,
                f"an F/T offset of {level} appears at 2.5 s, after the zeroing; "
                "a guidance to reach-left at 10 s",
                20.0,
                guide(start=10.0) + table("sensor", step=vec, step_time=2.5),
                task,
            )
        )
    for pct in (2, 5, 10):
        add(
            scenario(
                f"sensor-spikes-{pct}pct",
                "sensor: spikes",
                f"{pct} % of ticks, 70-280 N",
                f"in-range spikes of 70-280 N on {pct} % of the ticks; a guidance to reach-left",
                14.0,
                guide() + table("sensor", spike_rate=pct / 100, spike_magnitude=280.0),
                task,
            )
        )
    for mult in (1, 5):
        add(
            scenario(
                f"sensor-nan-dropout-{mult}x",
                "sensor: NaN and dropouts",
                f"{mult}x default rates",
                f"NaN samples and dropouts at {mult} times the default rates; a guidance to reach-left",
                14.0,
                guide() + table("sensor", nan_rate=0.01 * mult, dropout_rate=0.005 * mult),
                task,
            )
        )
    # -- a committed robot switched to a similar task ----------------------------------------------
    switch_base = ('duration = 10.0\nstart = [0.05, -0.30, 0.38]\ntask = "reach-left"\n'
                   'tasks = ["retreat", "reach-left", "reach-right", "{b}"]\nseed_variation = true\n\n'
                   '[variation]\nstart = [0.02, 0.02, 0.02]\nguidance_start = 0.2\n')
    for b, angle in (("reach-front-low", "28-36 deg"), ("reach-far-left", "38-43 deg"),
                     ("reach-front-high", "45-55 deg")):
        text = (f'# a robot running reach-left is guided toward {b}, whose field is {angle} away\n'
                f'name = "switch-{b}"\ndescription = "a robot running reach-left is guided toward {b} '
                f'({angle} away)"\nfamily = "task switch: similar tasks"\nlevel = "{angle}"\n'
                + switch_base.format(b=b) + guide(start=1.0, goal=f'"{b}"')
                # the first phase is cut short by the guidance on purpose: no final error there
                + table("expect", tasks=f'["{b}"]', recognition_time_s=2.0, final_error_m="false"))
        add((f"switch-{b}", text))
    # -- the 6-D wrench: torques on the tool -------------------------------------------------------
    out += torque_family()
    # -- robot -------------------------------------------------------------------------------
    for ms in (8, 24, 48):
        add(
            scenario(
                f"robot-delay-{ms}ms",
                "robot: command delay",
                f"{ms} ms",
                f"velocity commands reach the robot {ms} ms late; a guidance to reach-left",
                14.0,
                guide() + table("robot", command_delay=ms / 1000),
                task,
            )
        )
    for ms in (20, 50):
        add(
            scenario(
                f"robot-lag-{ms}ms",
                "robot: velocity lag",
                f"{ms} ms",
                f"a first-order lag of {ms} ms in the velocity loop; a guidance to reach-left",
                14.0,
                guide() + table("robot", velocity_lag=ms / 1000),
                task,
            )
        )
    return out


def torque_family() -> list[tuple[str, str]]:
    """The ``torque`` family: the detector on the full wrench (``[control] wrench = "full"``).

    Torque impacts, a twisting vibration and a slow twisting wobble must be rejected while a
    person's guidance (a push to reach-left) is still detected; people who turn the tool must be
    detected and followed, and the tool must come back to its nominal orientation after the
    let-go. The fixed baselines and the learned gate run these files on the force alone.
    """
    out = []
    add = out.append
    full = table("control", wrench='"full"')
    back = {"final_orientation_error_deg": 1.0}
    for nm in (10, 25):
        add(scenario(
            f"torque-impacts-{nm}Nm", "torque: impacts", f"{nm} N m",
            f"trains of {nm} N m torque impacts while moving and at rest; a guidance to reach-left",
            14.0,
            full + guide()
            + disturbance(kind='"impact"', start=0.6, end=2.6, rate=2.0, magnitude=float(nm), duration=0.015,
                          torque="true")
            + disturbance(kind='"impact"', start=9.5, end=12.5, rate=2.0, magnitude=float(nm), duration=0.015,
                          torque="true"),
            {"tasks": '["reach-left"]', **back}))
    add(scenario(
        "torque-vibration-2Nm", "torque: twisting vibration", "2 N m, 10-25 Hz",
        "a twisting vibration of 2 N m at 10-25 Hz while moving and at rest", 10.0,
        full + disturbance(kind='"vibration"', start=0.5, end=8.0, magnitude=2.0, frequency=15.0,
                           direction="[0.0, 0.0, 1.0]", torque="true"),
        {"tasks": "[]", **back}, variation="vibration_frequency = [10.0, 25.0]\n"))
    add(scenario(
        "torque-wobble-0.5Hz", "torque: slow twisting wobble", "2 N m at 0.5 Hz",
        "a cable-like twisting wobble of 2 N m at 0.5 Hz at rest (below sqrt(P_d D_rot) = 2.2 N m)", 14.0,
        full + disturbance(kind='"wobble"', start=4.5, end=12.5, magnitude=2.0, frequency=0.5,
                           direction="[0.0, 0.0, 1.0]", torque="true"),
        {"tasks": "[]", **back}))
    hold = "[0.0, -0.28, 0.38]"            # retreat's attractor: the tool is turned where it is
    for deg, axis in ((20, "vertical"), (40, "vertical"), (25, "horizontal")):
        turn = f"[0.0, 0.0, {float(deg)}]" if axis == "vertical" else f"[{float(deg)}, 0.0, 0.0]"
        add(scenario(
            f"torque-turn-{deg}deg-{axis}", "torque: re-orient the tool", f"{deg} deg about the {axis}",
            f"a person turns the tool {deg} degrees about the {axis} where it is; it turns back after the "
            f"let-go", 24.0,
            full + guide(goal=hold, turn_deg=turn, release='"goal"')
            + disturbance(kind='"impact"', start=18.0, end=21.0, rate=2.0, magnitude=15.0, duration=0.015,
                          torque="true"),
            {"tasks": "false", "final_error_m": "false", "turn_error_deg": 5.0, **back}))
    add(scenario(
        "torque-turn-weak-4Nm", "torque: re-orient the tool", "weak hand, 4 N m",
        "a weaker hand (at most 4 N m) turns the tool 30 degrees; a twist fills the tank more slowly "
        "(tau^2 / D_rot = 8 W: 1.2 s for a 4 N m step)", 24.0,
        full + guide(goal=hold, turn_deg="[0.0, 0.0, 30.0]", max_torque=4.0, release='"goal"'),
        {"tasks": "false", "final_error_m": "false", "detection_latency_s": 2.0, "turn_error_deg": 5.0,
         **back}))
    add(scenario(
        "torque-guide-and-turn", "torque: guide and turn", "to reach-left, 25 deg",
        "a person guides the tool to reach-left and turns it 25 degrees on the way; the orientation "
        "returns after the let-go while the robot finishes reach-left", 20.0,
        full + guide(turn_deg="[0.0, 0.0, -25.0]"),
        {"tasks": '["reach-left"]', **back}))
    return out


def smoke_suite() -> list[tuple[str, str]]:
    picks = {
        "people-offtask-between-the-tasks",
        "dist-wobble-0.3Hz",
        "sensor-bias-5Nmy",
        "sensor-spikes-5pct",
        "robot-delay-24ms",
    }
    return [s for s in default_suite() if s[0] in picks]


def _toml_value(value: str) -> str:
    """A number or a boolean (true, false) as it is, anything else as a TOML string."""
    if value in ("true", "false"):
        return value
    try:
        float(value)
    except ValueError:
        return f'"{value}"'
    return value


def with_control(text: str, key: str, value: str) -> str:
    """``text`` with ``[control] key = value`` set (in its ``[control]`` table, or a new one)."""
    line = f"{key} = {_toml_value(value)}"
    lines = text.splitlines()
    if "[control]" in lines:
        i = lines.index("[control]") + 1
        while i < len(lines) and lines[i].strip() and not lines[i].startswith("["):
            i += 1                      # after the table's last key: the keys keep their order
        lines.insert(i, line)
        return "\n".join(lines) + "\n"
    return text.rstrip("\n") + f"\n\n[control]\n{line}\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--control", metavar="KEY=VALUE", action="append",
                        help="write the default suite with this [control] key set in every file "
                             "(repeatable)")
    parser.add_argument("--only", metavar="NAMES",
                        help="with --control: only these scenarios (comma-separated)")
    parser.add_argument("--out", help="folder for --control (required with it)")
    args = parser.parse_args()
    shipped = HERE.parent
    if args.only and not args.control:
        parser.error("--only: expected --control KEY=VALUE with it")
    if args.control:
        pairs = [c.partition("=") for c in args.control]
        if not args.out or not all(sep and key and value for key, sep, value in pairs):
            parser.error(f"--control: expected KEY=VALUE and --out DIR, found {args.control} and "
                         f"--out {args.out}")
        scenarios = [*default_suite(), ("fig13", (shipped / "fig13.toml").read_text())]
        if args.only:
            names = [n.strip() for n in args.only.split(",") if n.strip()]
            known = {n for n, _ in scenarios}
            unknown = [n for n in names if n not in known]
            if unknown:
                parser.error(f"--only: expected names of the default suite's scenarios, found {unknown[0]!r}")
            scenarios = [(n, t) for n, t in scenarios if n in names]
        target = Path(args.out)
        target.mkdir(parents=True, exist_ok=True)
        for name, text in scenarios:
            for key, _, value in pairs:
                text = with_control(text, key, value)
            (target / f"{name}.toml").write_text(text)
        keys = ", ".join(f"{key} = {_toml_value(value)}" for key, _, value in pairs)
        print(f"{target}: {len(scenarios)} scenario files with [control] {keys}")
        return
    for folder, scenarios, copies in (
        ("default", default_suite(), ("fig13",)),
        ("smoke", smoke_suite(), ("short",)),
    ):
        target = HERE / folder
        target.mkdir(exist_ok=True)
        for old in target.glob("*.toml"):
            old.unlink()
        for name in copies:  # the seeds of the paper's story
            scenarios = [*scenarios, (name, (shipped / f"{name}.toml").read_text())]
        for name, text in scenarios:
            (target / f"{name}.toml").write_text(text)
        print(f"{folder}: {len(scenarios)} scenario files")


if __name__ == "__main__":
    main()
