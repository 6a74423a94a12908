"""A controller set: the directory of five YAML files that holds every parameter the pushing modes,
the transit, the push controller, the search (with its EvalSim rollouts) and the execution use.

Which file owns what (each parameter is written in exactly one file, with its unit in a comment):

  modes.yaml     ModeConfig       pushing modes: weights, contact candidates, the pre-contact
                                  standoff (EvalSim and the execution place the robots by it), the
                                  intents' push speed
  transit.yaml   TransitConfig    transit grid and margins, transit speed, the transit follower's
                                  gain and speed cap (it also drives the vehicle)
  push_mpc.yaml  PushMpcConfig    the push controller's gains and limits (docs/control.md)
  search.yaml    SearchConfig     the search's budgets and costs, the vehicle's cruise speed (the
                                  presearch's travel cost and the execution's drive); section
                 evalsim:         EvalSimConfig: the rules of a rollout (step, horizon, stop rules,
                                  success margins, near bodies), shared by the execution
  execution.yaml ExecConfig       the world's step, replanning, the vehicle's drive, e-stop; section
                 hardware:        HardwareConfig: the LCM station's safety and timing limits

`ControllerSet.load(DIR)` reads the five files once (every key required: a set is complete, so a
run can be traced to all of its gains; but for the settings added since sets were first written,
`LATER`: a set written before them is read with their defaults, named in its provenance), checks types and ranges (one line naming the file and the
key, exit 2), hashes the files (`digest`: provenance in every report) and hands each layer its
dataclass. The EvalSim rules carry the set's push controller, transit and modes (`evalsim`). A set
is a plain picklable value: `pichs bench` sends it to its workers with each job, and the planner
service's process gets it inside the planner it forks with. `with_settings` applies `--set
key=value` overrides, checked like the files; `save` writes a set (the source files with the
changed values, comments kept).
"""
from __future__ import annotations

import dataclasses
import hashlib
import re
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

from pichs_drake.apps.options import MAX_SEED, MAX_TIME_S, in_range
from pichs_drake.config import CONTROLLERS_DIR, coerce_setting, read_sections, settings
from pichs_drake.control.push_mpc import PushMpcConfig
from pichs_drake.errors import InputError, InputFileError
from pichs_drake.evalsim.rules import EvalSimConfig
from pichs_drake.execution.config import ExecConfig
from pichs_drake.files import atomic_write, parse_yaml, parse_yaml_bytes, read_input
from pichs_drake.modes.solve import ModeConfig
from pichs_drake.modes.transit import TransitConfig
from pichs_drake.search.config import SearchConfig
from pichs_drake.world.lcm_station import HardwareConfig

# file -> {None: the dataclass of its top level, section name: the dataclass of that section}
LAYOUT: dict[str, dict[str | None, type]] = {
    "modes.yaml": {None: ModeConfig},
    "transit.yaml": {None: TransitConfig},
    "push_mpc.yaml": {None: PushMpcConfig},
    "search.yaml": {None: SearchConfig, "evalsim": EvalSimConfig},
    "execution.yaml": {None: ExecConfig, "hardware": HardwareConfig},
}
FILES = tuple(LAYOUT)
# The ControllerSet attribute that holds each (file, section).
ATTRIBUTE = {("modes.yaml", None): "modes", ("transit.yaml", None): "transit", ("push_mpc.yaml", None): "mpc",
             ("search.yaml", None): "search", ("search.yaml", "evalsim"): "rules",
             ("execution.yaml", None): "execution", ("execution.yaml", "hardware"): "hardware"}

# Ranges. Every number of a set is finite and at least 0 (each element of a list too); those named
# here have other bounds: (lo, hi, lo_open, hi_open), a None bound is none. Names are qualified
# (`file stem.section.key`, as `--set` takes them).
_POS = (0.0, None, True, False)  # more than 0: periods, steps, speeds, grid sizes (they divide)
_FRACTION = (0.0, 1.0, False, False)
BOUNDS: dict[str, tuple[float | None, float | None, bool, bool]] = {
    **{f"modes.{k}": _POS for k in ("spacing_m", "push_speed_mps")},
    "modes.neighbour_angle_deg": (0.0, 90.0, False, False),
    **{f"modes.{k}": (1, None, False, False) for k in ("max_candidates", "solver_candidates", "keep_best")},
    **{f"transit.{k}": _POS for k in ("cell_m", "speed_mps", "check_step_m", "follow_max_speed_mps", "schedule_step_s")},
    **{f"push_mpc.{k}": _POS for k in ("period_s", "step_s", "max_speed_mps", "approach_speed_mps")},
    "push_mpc.horizon": (1, None, False, False),
    "push_mpc.cone_fraction": (0.0, 1.0, True, False),
    "search.time_limit_s": (0.0, MAX_TIME_S, True, False),
    **{f"search.{k}": _POS for k in ("pose_res_m", "pose_res_rad", "grid_m", "vehicle_speed_mps")},
    "search.failure_memo_m": (0.0, 100.0, False, False),
    **{f"search.{k}": (0.0, 100.0, False, False) for k in ("concurrent_margin_m", "concurrent_joint_m")},
    **{f"search.{k}": (1, None, False, False) for k in ("gaps_per_node", "max_depth", "rollouts_per_round",
                                                        "modes_per_obstacle")},
    "search.workers": (0, 256, False, False),
    **{f"search.evalsim.{k}": _POS for k in ("time_step_s", "horizon_s", "chunk_s", "slow_check_s", "contact_lost_s",
                                             "stall_window_s", "settle_check_s")},
    **{f"execution.{k}": _POS for k in ("time_step_s", "tick_s", "push_horizon_s", "transit_timeout_s",
                                        "replan_dist_m", "replan_angle_rad", "drive_timeout_s")},
    "execution.adapt_stuck_fraction": _FRACTION,
    **{f"execution.{k}": (1.0, None, False, False) for k in ("adapt_mass_factor", "adapt_max_factor", "adapt_global_factor")},
    "execution.park_spots": (1, None, False, False),
    "execution.sleep_margin_m": (0.0, 1.0, False, False),
    "execution.mismatch": (0.0, 1.0, False, True),
    "execution.seed": (0, MAX_SEED, False, False),
    **{f"execution.hardware.{k}": _POS for k in settings(HardwareConfig)},
}
# Settings that must be at least another one of the same set: (name, at least this one, why).
AT_LEAST = (
    ("transit.follow_max_speed_mps", "transit.speed_mps", "a follower capped below its paths' speed never keeps up"),
    ("transit.follow_max_speed_mps", "search.vehicle_speed_mps", "the follower drives the vehicle too"),
    ("execution.drive_margin_max_m", "execution.drive_margin_m", "the widest corridor the vehicle looks for"),
    ("search.corridor_margin_m", "execution.drive_margin_m",
     "the search's goal guarantees a corridor this much wider than W on each side, and the drive asks for no more"),
    ("execution.park_clearance_m", "execution.arrive_tol_m", "a robot that stopped within arrive_tol_m of its "
     "parking spot must be clear of the vehicle's corridor"),
    ("execution.adapt_max_factor", "execution.adapt_mass_factor", "the largest belief of a mass"),
)


def qualified(file: str, section: str | None, key: str) -> str:
    """A parameter's name in the set: `push_mpc.q_position`, `search.evalsim.horizon_s`."""
    return ".".join(x for x in (Path(file).stem, section, key) if x)


@lru_cache(maxsize=1)
def parameters() -> dict[str, tuple[str, str | None, str, type]]:
    """Every parameter of a set: {qualified name: (file, section, key, dataclass)} (not to be changed)."""
    return {qualified(f, s, k): (f, s, k, schema) for f, layout in LAYOUT.items() for s, schema in layout.items()
            for k in settings(schema)}


# Settings added after controller sets were first written (commit 860934c): a set without one is still
# read, with the setting's default, and its provenance names it ("defaults"); a set written today has them all.
LATER = frozenset({
    "modes.fewest_robots", "transit.concurrent_clearance_m", "transit.schedule_step_s", "search.failure_memo_m",
    "search.escape_step_m", "search.escape_reach_m", "execution.park_spots", "execution.park_replans",
    "execution.adapt_global_factor", "search.concurrent_pushes", "search.concurrent_margin_m", "search.concurrent_joint_m",
    "search.idle_slack_m", "search.widen", "search.defer_unbalanced", "search.repair", "search.chain_pushes", "search.chain_blockers",
    "execution.drive_reroutes", "execution.drive_stop_m", "transit.tight_margin_m", "execution.sleep_margin_m",
})


def _later_of(name: str) -> dict[str | None, set[str]]:
    """{section: keys} of LATER in file `name`."""
    out: dict[str | None, set[str]] = {}
    for q in LATER:
        f, s, k, _ = parameters()[q]
        if f == name:
            out.setdefault(s, set()).add(k)
    return out


def default_dir() -> Path:
    """The shipped set: the repository's controllers/ (the installed package's copy elsewhere)."""
    return CONTROLLERS_DIR


@dataclass(frozen=True)
class ControllerSet:
    """Every parameter of one run, loaded from a directory (module docstring)."""

    path: str  # the directory, resolved
    digest: str  # sha256 over the five files (name and bytes, in FILES order)
    modes: ModeConfig
    transit: TransitConfig
    mpc: PushMpcConfig
    search: SearchConfig
    rules: EvalSimConfig  # search.yaml's evalsim section (its mpc, transit and modes: see `evalsim`)
    execution: ExecConfig
    hardware: HardwareConfig
    overrides: tuple[tuple[str, Any], ...] = ()  # (qualified name, value) applied after the files
    defaults: tuple[str, ...] = ()  # LATER settings the files lack (their defaults are used)
    texts: dict[str, str] = field(default_factory=dict, repr=False, compare=False)  # the files as read

    @property
    def evalsim(self) -> EvalSimConfig:
        """The rollout rules with this set's push controller, transit and pushing modes."""
        return dataclasses.replace(self.rules, mpc=self.mpc, transit=self.transit, modes=self.modes)

    def provenance(self) -> dict:
        """What reports record of the set: {"path", "hash"} (and "overrides" when there are any)."""
        out: dict[str, Any] = {"path": self.path, "hash": self.digest}
        if self.overrides:
            out["overrides"] = {k: v for k, v in self.overrides}
        if self.defaults:
            out["defaults"] = {k: self.value(k) for k in self.defaults}
        return out

    def value(self, name: str) -> Any:
        """The value of a parameter by qualified name (or by its key alone when that is unique)."""
        f, s, k, _ = resolve(name)
        return getattr(getattr(self, ATTRIBUTE[(f, s)]), k)

    # ------------------------------------------------------------------------------ loading

    @staticmethod
    def load(directory: str | Path | None = None) -> "ControllerSet":
        """Read and check the set in `directory` (None: `default_dir()`); raises InputError."""
        d = Path(directory) if directory is not None else default_dir()
        if not d.is_dir():
            raise InputFileError(str(d), "(file)", "is not a directory (a controller set is a directory of "
                                 f"{', '.join(FILES)})")
        strays = sorted(p.name for p in d.glob("*.y*ml") if p.name not in FILES)
        if strays:
            raise InputFileError(str(d / strays[0]), "(file)", f"is no file of a controller set ({', '.join(FILES)})")
        h = hashlib.sha256()
        parts: dict[tuple[str, str | None], Any] = {}
        texts = {}
        lacking: list[str] = []
        for name in FILES:
            src = str(d / name)
            data = read_input(src, "controller file")
            h.update(name.encode() + b"\0" + data + b"\0")
            texts[name] = data.decode("utf-8", errors="replace")
            yaml = parse_yaml_bytes(data, src)
            later = _later_of(name)
            for s, obj in read_sections(yaml, LAYOUT[name], src, complete=True, later=later).items():
                parts[(name, s)] = obj
                at = yaml if s is None else (yaml or {}).get(s) or {}
                lacking += [qualified(name, s, k) for k in sorted(later.get(s, ())) if k not in at]
        cs = ControllerSet(str(d.resolve()), h.hexdigest(), texts=texts, defaults=tuple(sorted(lacking)),
                           **{ATTRIBUTE[key]: obj for key, obj in parts.items()})
        cs.check({n: str(d / f) for n, (f, *_) in parameters().items()})
        return cs

    def with_settings(self, items: list[str] | tuple[str, ...]) -> "ControllerSet":
        """This set with `--set key=value` overrides (key qualified, or alone when unique; value
        YAML: `0.5`, `true`, `[1, 1, 0.2]`), each checked like a file's; raises InputError."""
        pairs = []
        for item in items:
            key, eq, text = item.partition("=")
            if not eq or not key.strip():
                raise InputError(f"--set {item[:80]!r}: expected KEY=VALUE")
            pairs.append((key.strip(), parse_yaml(text, f"--set {key.strip()[:80]}")))
        return self.with_values(pairs)

    def with_values(self, pairs) -> "ControllerSet":
        """This set with parameters (name, value as loaded from YAML) changed, each checked like a
        file's (see with_settings); raises InputError."""
        cs = self
        for key, raw in pairs:
            f, s, k, schema = resolve(key)
            q = qualified(f, s, k)
            value = coerce_setting(schema, k, raw, "--set", q)
            attr = ATTRIBUTE[(f, s)]
            cs = dataclasses.replace(cs, **{attr: dataclasses.replace(getattr(cs, attr), **{k: value})},
                                     overrides=tuple((n, v) for n, v in cs.overrides if n != q) + ((q, value),))
        changed = dict(cs.overrides)
        cs.check({n: "--set" if n in changed else str(Path(self.path) / f) for n, (f, *_) in parameters().items()})
        return cs

    def check(self, sources: dict[str, str]) -> None:
        """Every number in its range (BOUNDS, else >= 0) and the AT_LEAST relations; raises
        InputFileError naming `sources[name]` (the file, or --set) and the key."""
        for name, (f, s, k, _) in parameters().items():
            v = self.value(name)
            lo, hi, lo_open, hi_open = BOUNDS.get(name, (0.0, None, False, False))
            for x in (v if isinstance(v, (list, tuple)) else [v]):
                if isinstance(x, bool) or not isinstance(x, (int, float)):
                    continue
                try:
                    in_range(x, "", lo, hi, lo_open=lo_open, hi_open=hi_open, integer=isinstance(x, int))
                except InputError as e:
                    raise InputFileError(sources[name], _field(sources[name], name), str(e).lstrip(": ")) from None
        for name, low, why in AT_LEAST:
            if self.value(name) < self.value(low):
                raise InputFileError(sources[name], _field(sources[name], name), f"must be at least {low} "
                                     f"({self.value(low):g}): {why}; got {self.value(name):g}")

    # ------------------------------------------------------------------------------ saving

    def save(self, directory: str | Path, header: str = "") -> Path:
        """Write this set to `directory` (made if needed): the files it was read from, with the
        lines of overridden parameters changed (their comments kept) and `header` as a comment on
        top of each changed file. The written set loads back to this one (checked)."""
        d = Path(directory)
        edits: dict[str, list[tuple[str | None, str, Any]]] = {}
        for name, value in self.overrides:
            f, s, k, _ = resolve(name)
            edits.setdefault(f, []).append((s, k, value))
        for f in FILES:
            text = self.texts[f]
            if f in edits:
                for s, k, value in edits[f]:
                    text = _set_line(text, s, k, value, f)
                if header:
                    text = "".join(f"# {line}\n" for line in header.splitlines()) + text
            atomic_write(d / f, text)
        back = ControllerSet.load(d)
        if any(getattr(back, a) != getattr(self, a) for a in ATTRIBUTE.values()):
            raise InputError(f"{d}: the saved set does not load back to the tuned values")
        return d


def _field(source: str, name: str) -> str:
    """How an error names a parameter: its key in its file (`q_position`, `evalsim.horizon_s`), or
    its qualified name after --set."""
    if source == "--set":
        return name
    _, s, k, _ = resolve(name)
    return qualified("", s, k)


def resolve(name: str) -> tuple[str, str | None, str, type]:
    """(file, section, key, dataclass) of a parameter named `name`: qualified, or its key alone
    when no other file or section has that key; raises InputError naming the choices otherwise."""
    table = parameters()
    if name in table:
        return table[name]
    hits = [q for q, (_, _, k, _) in table.items() if k == name]
    if len(hits) == 1:
        return table[hits[0]]
    if hits:
        raise InputError(f"--set {name}: more than one parameter has that name; write one of {', '.join(hits)}")
    raise InputError(f"--set {name[:80]}: no such parameter (a key of {', '.join(FILES)}, e.g. push_mpc.q_position)")


def _set_line(text: str, section: str | None, key: str, value: Any, file: str) -> str:
    """`text` (a set's YAML file) with the value of `key` (in `section`, or at the top level)
    replaced by `value` on its own line, the comment after it kept."""
    lines = text.splitlines(keepends=True)
    inside = section is None
    for i, line in enumerate(lines):
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        top = not line[0].isspace()
        if section is not None and top:
            inside = line.split(":")[0].strip() == section
            continue
        if inside and (top == (section is None)):
            m = re.match(r"(\s*)" + re.escape(key) + r"(\s*:\s*)(\[[^\]]*\]|[^#\s]+)(.*)", line, re.S)
            if m:
                new, rest = _yaml_value(value), m.group(4)
                pad = len(m.group(3)) - len(new)  # keep the comments' column where there is room
                if rest.startswith(" ") and rest.strip():
                    rest = " " * max(1, len(rest) - len(rest.lstrip(" ")) + pad) + rest.lstrip(" ")
                lines[i] = m.group(1) + key + m.group(2) + new + rest
                return "".join(lines)
    raise InputError(f"{file}: {qualified('', section, key)}: not found on a line of its own to change")


def _yaml_value(value: Any) -> str:
    """A setting's value as YAML flow text: true, 0.25, [1.0, 1.0, 0.2]."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_yaml_value(v) for v in value) + "]"
    if isinstance(value, float):
        return repr(value)
    return str(value)
