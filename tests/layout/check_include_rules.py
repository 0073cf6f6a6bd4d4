#!/usr/bin/env python3
"""The house's include rules (ARCHITECTURE.md), checked on every project include of every room.

Data flows utilities -> models -> recordings -> scenarios -> simulation -> planners -> metrics ->
experiments; a room includes from the rooms below it (and its own), never from above, and a few
headers are internal to their room. Run from anywhere: check_include_rules.py [SOURCE_ROOT].
Prints every broken rule as FILE:LINE: message and exits 1 if there is one.
"""

import pathlib
import re
import sys

# The planner-facing part of the simulation (CMake target merge::observation).
OBSERVATION = (
    "simulation/observation.h",
    "simulation/observation_features.h",
    "simulation/lane_end_guard.h",
)

# Room -> the include prefixes (folders or single headers) its files may use.
ALLOWED = {
    "utilities": ("utilities/",),
    "models": ("utilities/", "models/"),
    "recordings": ("utilities/", "models/", "recordings/"),
    "scenarios": ("utilities/", "models/", "recordings/", "scenarios/"),
    "simulation": ("utilities/", "models/", "recordings/", "scenarios/", "simulation/"),
    # Planners see the simulation through its observation types only: never the simulator, the
    # traffic model, a reader or a scenario.
    "planners": ("utilities/", "models/", "planners/") + OBSERVATION,
    "metrics": ("utilities/", "models/", "simulation/trace.h", "metrics/") + OBSERVATION,
    "experiments": ("utilities/", "models/", "recordings/", "scenarios/", "simulation/",
                    "planners/", "metrics/", "experiments/"),
    "python": ("utilities/", "models/", "recordings/", "scenarios/", "simulation/", "planners/",
               "metrics/", "experiments/", "python/"),
}

# The observation target's own files may use only what that target links (models, utilities).
OBSERVATION_FILES_ALLOWED = ("utilities/", "models/") + OBSERVATION

# Headers internal to a folder: only files under that folder may include them.
INTERNAL = {
    "recordings/csv_cursor.h": "recordings/",
    "recordings/exid/exid_tracks_meta_lines.h": "recordings/exid/",
    "simulation/traffic_model_parts.h": "simulation/",
    "planners/mpc/mpc_plan_steps.h": "planners/mpc/",
    "planners/ompl/ompl_sst_internal.h": "planners/ompl/",
    "experiments/experiment_config_parts.h": "experiments/",
    "experiments/tables_parts.h": "experiments/",
}

INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"')


def check(root: pathlib.Path) -> list:
    problems = []
    for room, allowed in ALLOWED.items():
        for path in sorted((root / room).rglob("*")):
            if path.suffix not in (".h", ".cc"):
                continue
            rel = path.relative_to(root).as_posix()
            own = allowed
            if rel.removesuffix(".cc") + ".h" in OBSERVATION:
                own = OBSERVATION_FILES_ALLOWED
            for number, line in enumerate(path.read_text(errors="replace").splitlines(), 1):
                match = INCLUDE.match(line)
                if not match:
                    continue
                target = match.group(1)
                if "/" not in target:
                    continue  # a header beside the file or a generated one
                if not any(target == a or (a.endswith("/") and target.startswith(a))
                           for a in own):
                    problems.append(f"{rel}:{number}: {room}/ may not include \"{target}\" "
                                    f"(allowed: {', '.join(own)})")
                owner = INTERNAL.get(target)
                if owner is not None and not rel.startswith(owner):
                    problems.append(f"{rel}:{number}: \"{target}\" is internal to {owner}")
    return problems


def self_test() -> int:
    """The checker finds what it is for: a planner that includes the simulator, a scenario file
    that includes a planner, a reader's internal header used outside its folder."""
    import tempfile
    with tempfile.TemporaryDirectory() as tmp:
        root = pathlib.Path(tmp)
        for room in ALLOWED:
            (root / room).mkdir()
        (root / "planners" / "p.cc").write_text('#include "simulation/simulator.h"\n'
                                                '#include "simulation/observation.h"\n')
        (root / "scenarios" / "s.h").write_text('#include "planners/planner.h"\n')
        (root / "simulation" / "t.cc").write_text('#include "recordings/csv_cursor.h"\n')
        (root / "simulation" / "observation_features.cc").write_text(
            '#include "simulation/simulator.h"\n')
        found = check(root)
        expected = ["planners/p.cc:1:", "scenarios/s.h:1:", "simulation/t.cc:1:",
                    "simulation/observation_features.cc:1:"]
        ok = len(found) == len(expected) and all(
            any(problem.startswith(e) for problem in found) for e in expected)
        print("\n".join(found))
        print(f"check_include_rules --self-test: {'ok' if ok else 'FAILED'}")
        return 0 if ok else 1


def main() -> int:
    if len(sys.argv) > 1 and sys.argv[1] == "--self-test":
        return self_test()
    root = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else
                        pathlib.Path(__file__).resolve().parents[2])
    missing = [room for room in ALLOWED if not (root / room).is_dir()]
    if missing:
        print(f"check_include_rules: no folder {', '.join(missing)} under {root}")
        return 1
    problems = check(root)
    for problem in problems:
        print(problem)
    count = sum(1 for room in ALLOWED for p in (root / room).rglob("*") if p.suffix in (".h", ".cc"))
    print(f"check_include_rules: {count} files, {len(problems)} broken rules")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
