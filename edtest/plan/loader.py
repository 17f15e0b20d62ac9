"""Load and validate a test plan (and the vehicle file it names), every error with file and line.

``load_plan(path)`` reads the plan with line marks, puts its vehicle file underneath (the plan's
own ``conversion``/``eds``/``battery`` keys win, key by key), gives each drive system of a
comparison the plan's ``eds`` with its own keys changed, resolves file paths (relative to the file
that names them), validates each check against its registered type, validates the whole plan,
then checks what refers to what (road-test rows to operating points, checks to the sections
they need). Everything wrong is reported, one line each, as a :class:`~edtest.errors.PlanError`
(:class:`~edtest.plan.messages.PlanErrors` for several).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from pydantic import ValidationError

import edtest
from edtest.checks.registry import CheckParams, check_types
from edtest.errors import CycleError, InputError, PlanError
from edtest.fsutil import regular_file_problem
from edtest.params import BatteryParams, ConversionParams, EdsParams, VehicleParams
from edtest.plan.crossrefs import cross_check
from edtest.plan.messages import from_validation_error, raise_all, suggest
from edtest.plan.model import Plan, PlanSource, VehicleFileModel
from edtest.plan.setup import battery_params, conversion_params, eds_params, vehicle_params
from edtest.plan.yamlfile import Marks, PathKey, dotted, merge, read_yaml

#: Prefix of a file shipped inside the edtest package, e.g. ``package:data/eds/bus_pmsm_map.csv``.
PACKAGE_PREFIX = "package:"
#: Largest map or cycle file a plan may name, bytes.
MAX_INPUT_BYTES = 50_000_000
_VEHICLE_SECTIONS = ("vehicle", "conversion", "eds", "battery")


def _where(marks: Marks, path: PathKey, file: Path) -> tuple[str, int | None]:
    w = marks.value(path)
    return (w.file, w.line) if w else (str(file), None)


def _error(message: str, marks: Marks, path: PathKey, file: Path, *, key: bool = False) -> PlanError:
    w = marks.key(path) if key else marks.value(path)
    return PlanError(message, file=w.file if w else file, line=w.line if w else None,
                     field=dotted(path) or None)


def resolve_file(value: str, written_in: str | Path) -> Path:
    """A path as written in a file: ``package:...`` inside edtest, else relative to that file."""
    if value.startswith(PACKAGE_PREFIX):
        package = Path(edtest.__file__).resolve().parent
        inside = (package / value[len(PACKAGE_PREFIX):]).resolve()
        if package not in inside.parents:
            raise ValueError(f"a {PACKAGE_PREFIX} path must stay inside the edtest package, got "
                             f"{value!r}")
        return inside
    path = Path(value).expanduser()
    return path if path.is_absolute() else (Path(written_in).resolve().parent / path)


def _resolve_in_place(data: dict[str, Any], marks: Marks, path: PathKey, what: str,
                      files: dict[str, Path], tag: str, errors: list[PlanError], plan: Path,
                      check: Callable[[Path], Any] | None = None) -> None:
    """Replace the path string at ``path`` by an absolute path; an error if the file is missing.

    ``check`` (given the resolved path) may read the file and raise an InputError for its content.
    """
    parent: Any = data
    for part in path[:-1]:
        parent = parent.get(part) if isinstance(parent, dict) else (
            parent[part] if isinstance(parent, list) and isinstance(part, int)
            and part < len(parent) else None)
        if parent is None:
            return
    if not isinstance(parent, dict) or not isinstance(parent.get(path[-1]), str):
        return  # absent or of the wrong type: the schema reports it
    written = parent[path[-1]]
    file, _ = _where(marks, path, plan)
    try:
        resolved = resolve_file(written, file)
    except ValueError as error:
        errors.append(_error(str(error), marks, path, plan))
        return
    problem = regular_file_problem(resolved, MAX_INPUT_BYTES)
    if problem is not None:
        errors.append(_error(f"{what} {'not found' if problem == 'not found' else problem}: "
                             f"{written!r} (looked for {resolved})", marks, path, plan))
        return
    parent[path[-1]] = str(resolved)
    files[tag] = resolved
    if check is not None:
        try:
            check(resolved)
        except InputError as error:  # a bad row inside the file: name the file, line and column
            errors.append(PlanError(error.message, file=error.file or resolved, line=error.line,
                                    field=error.field))


def _check_map(path: Path) -> None:
    from edtest.plant.eds import load_efficiency_map

    load_efficiency_map(path)


def _read_vehicle_file(value: Any, marks: Marks, plan: Path) -> tuple[dict[str, Any], Marks, Path]:
    """The vehicle file named by the plan's ``vehicle:`` (a path, or a mapping with ``file:``)."""
    written = value if isinstance(value, str) else value.get("file")
    if not isinstance(written, str):
        raise _error(f"expected a file path, got {written!r}", marks, ("vehicle", "file"), plan)
    at = ("vehicle",) if isinstance(value, str) else ("vehicle", "file")
    try:
        path = resolve_file(written, plan)
    except ValueError as error:
        raise _error(str(error), marks, at, plan) from None
    problem = regular_file_problem(path)
    if problem is not None:
        raise _error(f"vehicle file {problem}: {written!r} (looked for {path})", marks, at, plan)
    vf = read_yaml(path, what="vehicle file")
    errors = [PlanError("unknown section" + suggest(str(k), VehicleFileModel.model_fields),
                        file=path, line=vf.marks.key((k,)).line, field=str(k))
              for k in vf.data if k not in VehicleFileModel.model_fields]
    raise_all(errors)
    return vf.data, vf.marks, path


def _with_vehicle_file(data: dict[str, Any], marks: Marks, plan: Path,
                       files: dict[str, Path]) -> tuple[dict[str, Any], Marks]:
    value = data.get("vehicle")
    if not (isinstance(value, str) or (isinstance(value, dict) and "file" in value)):
        return data, marks
    vdata, vmarks, vpath = _read_vehicle_file(value, marks, plan)
    files["vehicle"] = vpath
    base = {k: vdata[k] for k in _VEHICLE_SECTIONS if k in vdata}
    over = {k: v for k, v in data.items() if k != "vehicle"}
    if isinstance(value, dict):  # the plan changes some of the file's vehicle keys
        over["vehicle"] = {k: v for k, v in value.items() if k != "file"}
    merged, merged_marks = merge(base, vmarks, over, marks)
    for key in ("values", "keys"):  # the plan's own "vehicle:" line stays the section's home
        if ("vehicle",) in getattr(marks, key):
            getattr(merged_marks, key)[("vehicle",)] = getattr(marks, key)[("vehicle",)]
    return merged, merged_marks


def _with_systems(data: dict[str, Any], marks: Marks) -> tuple[dict[str, Any], Marks]:
    """Give each ``systems[i].eds`` and ``.control`` the plan's sections underneath."""
    systems = data.get("systems")
    if not isinstance(systems, list):
        return data, marks
    out = dict(data)
    out["systems"] = []
    for i, system in enumerate(systems):
        for section in ("eds", "control"):
            base = data.get(section)
            if not (isinstance(system, dict) and isinstance(base, dict)
                    and isinstance(system.get(section, {}), dict)):
                continue
            at = ("systems", i, section)
            merged, sub = merge(base, marks.moved((section,), at), system.get(section, {}), marks, at)
            marks.update(sub)
            if at not in marks.values:
                where = marks.value(("systems", i)) or marks.value((section,))
                if where is not None:
                    marks.values[at] = where
            system = {**system, section: merged}
        out["systems"].append(system)
    return out, marks


def _validate_checks(data: dict[str, Any], marks: Marks, plan: Path,
                     errors: list[PlanError]) -> None:
    """Validate each check with its registered type's model; replace the dicts by models."""
    checks = data.get("checks")
    if not isinstance(checks, list):
        return
    types = check_types()
    validated: list[CheckParams] = []
    for i, item in enumerate(checks):
        at: PathKey = ("checks", i)
        if not isinstance(item, dict):
            errors.append(_error(f"expected a mapping with name and type, got {item!r}", marks,
                                 at, plan))
            continue
        type_name = item.get("type")
        if type_name is None:
            errors.append(_error("missing (required): the check type" + suggest("", types),
                                 marks, at + ("type",), plan))
            continue
        ctype = types.get(type_name) if isinstance(type_name, str) else None
        if ctype is None:
            errors.append(_error(f"unknown check type {type_name!r}" + suggest(str(type_name), types),
                                 marks, at + ("type",), plan))
            continue
        try:
            validated.append(ctype.params.model_validate(item))
        except ValidationError as exc:
            errors.extend(from_validation_error(exc, ctype.params, item, marks, plan, prefix=at))
    data["checks"] = validated if len(validated) == len(checks) else []


def _validate_cycle(data: dict[str, Any], marks: Marks, plan: Path, files: dict[str, Path],
                    errors: list[PlanError]) -> None:
    from edtest.cycles import find_builtin, load_cycle
    from edtest.cycles.library import builtin_keys

    cycle = data.get("cycle")
    if not isinstance(cycle, dict):
        return
    name = cycle.get("name")
    if isinstance(name, str) and find_builtin(name) is None:
        errors.append(_error(f"unknown built-in cycle {name!r}" + suggest(name, builtin_keys())
                             + " (or give path: to a CSV file)", marks, ("cycle", "name"), plan))
    n_before = len(errors)
    _resolve_in_place(data, marks, ("cycle", "path"), "cycle file", files, "cycle", errors, plan)
    if len(errors) == n_before and isinstance(cycle.get("path"), str):
        unit = cycle.get("speed_unit", "kmh")
        try:
            load_cycle(Path(cycle["path"]), speed_unit=unit if unit in ("kmh", "mps") else None)
        except CycleError as error:
            errors.append(PlanError(error.message, file=error.file, line=error.line, field=error.field))


def _prepare(path: Path, overrides: tuple[dict[str, Any], Marks] | None = None,
             raw: bytes | None = None) -> tuple[dict[str, Any], PlanSource, list[PlanError]]:
    """Read a plan, merge its vehicle file and systems, resolve files, validate its checks."""
    plan_file = read_yaml(path, what="plan", raw=raw)
    if plan_file.kind == "sweep file":
        raise PlanError("a sweep file, not a test plan (it varies the parameters: of its base "
                        "plan:); run it with edtest sweep, or run its base plan", file=path)
    files: dict[str, Path] = {}
    data, marks = _with_vehicle_file(plan_file.data, plan_file.marks, path, files)
    if overrides is not None:  # a sweep's variant: its values (and their marks) win
        data, marks = merge(data, marks, overrides[0], overrides[1])
    data, marks = _with_systems(data, marks)
    errors: list[PlanError] = []
    _validate_cycle(data, marks, path, files, errors)
    _resolve_in_place(data, marks, ("eds", "efficiency_map_file"), "efficiency map file", files,
                      "efficiency_map", errors, path, _check_map)
    for i, system in enumerate(data.get("systems") or []):
        if isinstance(system, dict):
            name = system.get("name", i)
            _resolve_in_place(data, marks, ("systems", i, "eds", "efficiency_map_file"),
                              "efficiency map file", files, f"efficiency_map_{name}", errors, path,
                              _check_map)
    _validate_checks(data, marks, path, errors)
    source = PlanSource(path=path, text=plan_file.text, sha256=plan_file.sha256, marks=marks,
                        files=files)
    return data, source, errors


def _plan_kind(data: dict[str, Any], marks: Marks, plan: Path) -> tuple[Any, Callable[..., Any]]:
    """The plan model and cross-check for ``kind:`` (``cycle`` when absent)."""
    from edtest.plan.characterisation import CharacterisationPlan, characterisation_cross_check

    kinds: dict[str, tuple[Any, Callable[..., Any]]] = {
        "cycle": (Plan, cross_check),
        "characterisation": (CharacterisationPlan, characterisation_cross_check)}
    kind = data.get("kind", "cycle")
    if kind not in kinds:
        raise _error(f"unknown plan kind {kind!r}" + suggest(str(kind), kinds), marks, ("kind",),
                     plan)
    return kinds[kind]


def load_plan(path: str | Path, overrides: tuple[dict[str, Any], Marks] | None = None, *,
              as_run: str | None = None) -> Plan:
    """Load, validate and cross-check a test plan.

    Parameters
    ----------
    path
        The plan YAML.
    overrides
        ``(data, marks)`` merged over the plan (after its vehicle file) before validation: a
        sweep's variant. Errors in those values name the file and line their marks give, and
        file paths among them resolve relative to that file.
    as_run
        The plan's text as a run held it (a run folder's journal), read in place of the file at
        ``path``: its file paths resolve relative to ``path``'s folder, as they did in the run.

    Returns
    -------
    Plan
        With :attr:`Plan.text`, :attr:`Plan.sha256` and :attr:`Plan.path` of the file as read.

    Raises
    ------
    PlanError
        One line per problem: ``plan.yaml:42 vehicle.curb_mass_kg: expected a number > 0, got -5``.
    """
    path = Path(path)
    data, source, errors = _prepare(path, overrides,
                                    None if as_run is None else as_run.encode("utf-8"))
    model, checker = _plan_kind(data, source.marks, path)
    plan: Any = None
    try:
        plan = model.model_validate(data)
    except ValidationError as exc:
        errors.extend(from_validation_error(exc, model, data, source.marks, path))
    if plan is not None:
        plan._source = source
        errors.extend(checker(plan, source.marks, path))
    raise_all(errors)
    assert plan is not None
    return plan


class VehicleParts(tuple):  # noqa: SLOT001  (a 3-tuple with the battery beside it)
    """``(vehicle, conversion, eds)`` of a vehicle file, with ``.battery`` (or None) beside it."""

    battery: BatteryParams | None

    def __new__(cls, vehicle: VehicleParams, conversion: ConversionParams, eds: EdsParams,
                battery: BatteryParams | None) -> VehicleParts:
        self = super().__new__(cls, (vehicle, conversion, eds))
        self.battery = battery
        return self

    @property
    def vehicle(self) -> VehicleParams:
        return self[0]

    @property
    def conversion(self) -> ConversionParams:
        return self[1]

    @property
    def eds(self) -> EdsParams:
        return self[2]


def load_vehicle_file(path: str | Path) -> VehicleParts:
    """Load a vehicle file (``testplans/vehicles/ccbc_bus.yaml``) into SI parameters.

    Returns
    -------
    VehicleParts
        Unpacks as ``vehicle, conversion, eds = load_vehicle_file(path)``; ``.battery`` holds the
        file's battery (None when it has none).

    Raises
    ------
    PlanError
        Missing file, YAML error, unknown key, wrong or out-of-range value (file:line field).
    """
    path = Path(path)
    vf = read_yaml(path, what="vehicle file")
    if vf.kind == "test plan":
        raise PlanError("a test plan, not a vehicle file (a vehicle file holds vehicle:, "
                        "conversion:, eds: and battery:; a plan names its vehicle file in its "
                        "vehicle: key)", file=path)
    errors: list[PlanError] = []
    files: dict[str, Path] = {}
    _resolve_in_place(vf.data, vf.marks, ("eds", "efficiency_map_file"), "efficiency map file",
                      files, "efficiency_map", errors, path, _check_map)
    model: VehicleFileModel | None = None
    try:
        model = VehicleFileModel.model_validate(vf.data)
    except ValidationError as exc:
        errors.extend(from_validation_error(exc, VehicleFileModel, vf.data, vf.marks, path))
    raise_all(errors)
    assert model is not None
    return VehicleParts(vehicle_params(model.vehicle, model.conversion),
                        conversion_params(model.conversion), eds_params(model.eds),
                        None if model.battery is None else battery_params(model.battery))
