"""The curated mutation check: small, realistic bugs that the test suite must catch.

Each :class:`Mutation` replaces one exact piece of source (it must occur exactly once) in the
places where a silent error would corrupt results: the LAMMPS coefficient conversions, the D
switch, the Hessian, the stress, the shear map, the convergence rule, the error bounds, the
tables, the order of dumped rows, the deletion rule, A0, the Anderson-Darling critical values,
the ranking, resume and the plan. Each names the tests that must fail with it ("kill" it).

Run from the repository root (not collected by pytest: its name is not ``test_*.py``)::

    .venv/bin/python tests/mutations.py            # every mutation; exit 1 if any survives
    .venv/bin/python tests/mutations.py --list     # the list only
    .venv/bin/python tests/mutations.py error_bound ranking   # names containing these words

How: the repository (lmpnet/, tests/, examples/, pyproject.toml) is copied to a
temporary folder, and the copy is put first on ``PYTHONPATH`` so that it, not the editable
install, is imported (checked before anything runs). The named tests are run once unmutated
(they must pass: otherwise a "kill" would mean nothing), then each mutation is applied to the
copy, its tests run (``pytest -x``, the default markers and options switched off so slow tests
named here run too), and the file restored. The working tree is never written to, so an
interrupted check (Ctrl-C) leaves nothing behind; the copy is removed on exit.

When a bug is fixed, add the mutation that reintroduces it, with the test that now catches it.
"""

from __future__ import annotations

import argparse
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
COPIED = ("lmpnet", "tests", "examples", "pyproject.toml")
TIMEOUT = 900  # seconds per pytest run; a mutant that hangs counts as killed ("timeout")


@dataclass(frozen=True)
class Mutation:
    name: str
    file: str
    pattern: str
    replacement: str
    tests: tuple[str, ...]


def _t(*ids: str) -> tuple[str, ...]:
    return tuple(f"tests/{i}" for i in ids)


FITS, SHEAR, RELAX = "lmpnet/analysis/fits.py", "lmpnet/shear.py", "lmpnet/relaxation.py"
GEOMETRY = "lmpnet/geometry.py"
LAWS = "lmpnet/analysis/laws.py"
SPRINGS, OUTPUT = "lmpnet/springs.py", "lmpnet/engines/lammps/output.py"
LATTICES, STEPS = "lmpnet/generate/plane.py", "lmpnet/generate/steps.py"
FAILURE = "lmpnet/failure.py"

# Test ids (under tests/) that kill several mutations.
SOFT_MODE = "test_relaxation.py::test_error_bound_is_reached_when_the_residual_is_the_softest_mode"
STOPPED_EARLY = (
    "test_relaxation.py::test_error_bound_of_a_relaxation_stopped_early_is_valid_and_tight"
)
RANKING = "test_analysis_fits.py::test_ranking_follows_the_excess_where_the_statistic_would_not"
OFF_CENTRE = "test_relaxation.py::test_gamma_shears_an_off_centre_lattice_about_its_centre"
AFFINE_START = "test_shear.py::test_a_shear_starts_from_the_affine_image_of_the_whole_state"
LAMMPS_FORCES = "test_engine_lammps.py::test_initial_energy_and_forces_match_springs"
RESUME = "test_run.py::test_resume_computes_nothing_and_no_resume_recomputes_the_same_bits"
MARGIN = "test_failure.py::test_margin_is_reached_on_a_stopped_tripod_whose_decision_is_wrong"
ROWS = "test_output.py::test_bond_rows_in_any_order_read_back_aligned_with_the_edges"
TWO_NORM = "test_relaxation.py::test_convergence_is_decided_on_the_2_norm_of_the_interior_forces"
LATTICE = "test_shear.py::test_regular_lattice_of_zero_rest_springs_has_mu_sqrt3_k"
SCIPY_AD = "test_analysis_fits.py::test_ad_statistic_and_critical_value_are_scipys"
TRIPOD_STRESS = "test_shear.py::test_stress_error_is_reached_on_the_tripod_and_valid"
TRIPOD_MODULUS = "test_shear.py::test_modulus_error_bound_is_reached_on_the_tripod_and_valid"

MUTATIONS = (
    # -- the four the suite missed (issue 19) ------------------------------------------------------
    Mutation(
        "ranking by A^2 instead of the excess",
        FITS,
        "fits.sort(key=lambda f: (f.ad_excess,",
        "fits.sort(key=lambda f: (f.ad_statistic,",
        _t(RANKING),
    ),
    Mutation(
        "stress_error: first-order term / 100",
        SHEAR,
        "first = np.linalg.norm(grad[network.interior]) * delta",
        "first = np.linalg.norm(grad[network.interior]) * delta / 100",
        _t(TRIPOD_STRESS),
    ),
    Mutation(
        "exponential AD critical value: 0.6/m -> 0.6/m^2",
        LAWS,
        "1.321 / (1.0 + 0.6 / m)",
        "1.321 / (1.0 + 0.6 / m**2)",
        _t(SCIPY_AD),
    ),
    Mutation(
        "error_bound x 30",
        RELAX,
        "return (self.force_norm + self.force_floor) / mu",
        "return 30 * (self.force_norm + self.force_floor) / mu",
        _t(SOFT_MODE, STOPPED_EARLY),
    ),
    # -- kills that rested on one restating test or a side effect ----------------------------------
    Mutation(
        "bond rows taken in dump order (no permutation)",
        OUTPUT,
        "rows[index] = table",
        "rows[:] = table",
        _t(ROWS),
    ),
    Mutation(
        "shear about y = 0 instead of y - y_c",
        GEOMETRY,
        "out[:, 0] += gamma * (out[:, 1] - centre_y(network))",
        "out[:, 0] += gamma * out[:, 1]",
        _t(OFF_CENTRE, "test_failure.py::test_affine_maps_are_about_the_cells_centre"),
    ),
    Mutation(
        "shear about the bottom of the cell, not its centre",
        GEOMETRY,
        "return 0.5 * (network.cell[1] + network.cell[network.dim + 1])",
        "return network.cell[1]",
        _t(OFF_CENTRE),
    ),
    Mutation(
        "stretch about y = 0 instead of the cell's centre",
        GEOMETRY,
        "out[:, 1] = y_c + (1.0 + strain) * (out[:, 1] - y_c)",
        "out[:, 1] = (1.0 + strain) * out[:, 1]",
        _t("test_failure.py::test_affine_maps_are_about_the_cells_centre"),
    ),
    Mutation(
        "force norm: max-norm instead of the 2-norm",
        SPRINGS,
        "float(norms.max(initial=0.0)), float(np.linalg.norm(f))",
        "float(norms.max(initial=0.0)), float(norms.max(initial=0.0))",
        _t(TWO_NORM),
    ),
    Mutation(
        "converged on the largest force instead of the 2-norm",
        RELAX,
        "converged=bool(force_norm <= ftol),",
        "converged=bool(residual <= ftol),",
        _t(TWO_NORM),
    ),
    Mutation(
        "shear moves only the held boundary",
        RELAX,
        "x0 = sheared_positions(network, x0, gamma) if gamma else np.array(x0)",
        "x0 = np.where(network.boundary[:, None], sheared_positions(network, x0, gamma), x0)",
        _t(AFFINE_START),
    ),
    # -- coefficient conversions and the D switch --------------------------------------------------
    Mutation(
        "bond_style harmonic K = c2 (not c2/2)",
        SPRINGS,
        "np.column_stack([0.5 * self.c2, self.lt])",
        "np.column_stack([self.c2, self.lt])",
        _t("test_springs.py::test_lammps_coefficients", f"{LAMMPS_FORCES}[harmonic-harmonic-I]"),
    ),
    Mutation(
        "bond_style class2 K4 = c4/2 (not c4/4)",
        SPRINGS,
        "np.zeros_like(self.c2), 0.25 * self.c4])",
        "np.zeros_like(self.c2), 0.5 * self.c4])",
        _t(f"{LAMMPS_FORCES}[quartic-class2-I]"),
    ),
    Mutation(
        "D = 1: c2 = k l0 (not k / l0)",
        SPRINGS,
        "c2 = np.where(sd, network.k / l0, network.k)",
        "c2 = np.where(sd, network.k * l0, network.k)",
        _t("test_springs.py::test_two_nodes_closed_form"),
    ),
    Mutation(
        "D = 1: c4 = k / l0^2 (not k / l0^3)",
        SPRINGS,
        "network.k / l0**3",
        "network.k / l0**2",
        _t("test_springs.py::test_two_nodes_closed_form"),
    ),
    # -- Hessian, convexity, reference solve -------------------------------------------------------
    Mutation(
        "Hessian: h = c4 (not 2 c4)",
        SPRINGS,
        "h = 2.0 * self.c4.copy()",
        "h = 1.0 * self.c4.copy()",
        _t("test_springs.py::test_hessian_is_minus_force_derivative"),
    ),
    Mutation(
        "convexity: largest eigenvalue (no shift-invert)",
        SPRINGS,
        'eigsh(block, k=1, sigma=0.0, which="LM"',
        'eigsh(block, k=1, which="LM"',
        _t(STOPPED_EARLY),
    ),
    Mutation(
        "exact solve: boundary load with the wrong sign",
        "lmpnet/engines/reference.py",
        "rhs = -(l_ib @ start[~interior])",
        "rhs = (l_ib @ start[~interior])",
        _t("test_reference.py::test_harmonic_exact_solve"),
    ),
    # -- stress and modulus ------------------------------------------------------------------------
    Mutation(
        "stress: t * l instead of t / l",
        SHEAR,
        'over_length(state.bond_forces, state.bond_lengths), r, r)',
        'state.bond_forces * state.bond_lengths, r, r)',
        _t(f"{LATTICE}[reference]"),
    ),
    Mutation(
        "LAMMPS virial stress with the wrong sign",
        SHEAR,
        'return -state.extras["lammps"]["pressure"] * box',
        'return state.extras["lammps"]["pressure"] * box',
        _t("test_shear.py::test_stress_is_symmetric_and_matches_lammps_pressure"),
    ),
    Mutation(
        "stress_error propagates |F| instead of error_bound = |F| / mu",
        SHEAR,
        "    delta = state.error_bound\n",
        "    delta = state.force_norm\n",
        _t(TRIPOD_STRESS),
    ),
    Mutation(
        "modulus: one-sided difference over g (not 2 g)",
        SHEAR,
        "mu = (s_plus[0, 1] - s_minus[0, 1]) / (2.0 * gamma)",
        "mu = (s_plus[0, 1] - s_minus[0, 1]) / gamma",
        _t(f"{LATTICE}[reference]"),
    ),
    Mutation(
        "modulus bound: max of the two stress errors (not their sum)",
        SHEAR,
        "error = sum(stress_error(s) for s in (plus, minus))",
        "error = max(stress_error(s) for s in (plus, minus))",
        _t(TRIPOD_MODULUS),
    ),
    Mutation(
        "mu0 = sqrt(3) k / 2 (not / 4)",
        "lmpnet/units.py",
        "LATTICE_MODULUS = {2: np.sqrt(3.0) / 4.0,",
        "LATTICE_MODULUS = {2: np.sqrt(3.0) / 2.0,",
        _t(f"{LATTICE}[reference]"),
    ),
    Mutation(
        "lattice cell height ny rows (not ny - 1)",
        LATTICES,
        "return (0.0, 0.0, nx - 0.5, (ny - 1) * ROW_HEIGHT)",
        "return (0.0, 0.0, nx - 0.5, ny * ROW_HEIGHT)",
        _t(f"{LATTICE}[reference]"),
    ),
    # -- tables and dumped rows --------------------------------------------------------------------
    Mutation(
        "table force F = +dE/dr",
        SPRINGS,
        "spring_energy(r, c2, c4, lt), -spring_tension(r, c2, c4, lt)",
        "spring_energy(r, c2, c4, lt), spring_tension(r, c2, c4, lt)",
        _t(f"{LAMMPS_FORCES}[harmonic-table-I]"),
    ),
    Mutation(
        "bond rows: the sign of swapped ends ignored",
        OUTPUT,
        "sign = np.where(same_order, -1.0, 1.0)",
        "sign = np.full(len(aligned), -1.0)",
        _t(ROWS),
    ),
    Mutation(
        "LAMMPS bond force taken as the tension (sign)",
        OUTPUT,
        '"tensions": -aligned[:, force],',
        '"tensions": aligned[:, force],',
        _t(ROWS),
    ),
    Mutation(
        "atom rows taken in dump order",
        OUTPUT,
        "    table = table[order]\n",
        "    table = table\n",
        _t("test_output.py::test_atom_rows_in_any_order_read_back_by_id"),
    ),
    Mutation(
        "data file written with 12 digits",
        "lmpnet/engines/lammps/datafile.py",
        '["%d", "%d", "%d", "%.17g", "%.17g", "%.17g"]',
        '["%d", "%d", "%d", "%.12g", "%.12g", "%.12g"]',
        _t("test_datafile.py::test_write_read_roundtrip_is_bit_exact"),
    ),
    # -- failure -----------------------------------------------------------------------------------
    Mutation(
        "failure margin over 0.2 delta (not 2 delta)",
        FAILURE,
        "return gap / (2.0 * delta) if delta > 0",
        "return gap / (0.2 * delta) if delta > 0",
        _t(MARGIN),
    ),
    Mutation(
        "failure margin: gap in stretch, not in length",
        FAILURE,
        "np.abs(stretch - threshold) * state.network.l0",
        "np.abs(stretch - threshold)",
        _t(MARGIN),
    ),
    Mutation(
        "failure breaks the least stretched first",
        FAILURE,
        "order[np.lexsort((order, -stretch[order]))]",
        "order[np.lexsort((order, stretch[order]))]",
        _t("test_failure.py::test_pieces_cut_off_from_the_boundary_are_detached"),
    ),
    # -- AD critical values ------------------------------------------------------------------------
    Mutation(
        "normal AD critical value without the 2.25/n^2 term",
        LAWS,
        "0.752 / (1.0 + 0.75 / n + 2.25 / n**2)",
        "0.752 / (1.0 + 0.75 / n)",
        _t(SCIPY_AD),
    ),
    Mutation(
        "lognormal AD case on x instead of log x",
        LAWS,
        "return (*_ad_normal(np.log(xs)),",
        "return (*_ad_normal(xs),",
        _t(SCIPY_AD),
    ),
    # -- generation, pores, resume, plan -----------------------------------------------------------
    Mutation(
        "deletion leaves degree min_degree - 1",
        STEPS,
        "if degree[i] > min_degree and degree[j] > min_degree and open_[i] and open_[j]:",
        "if degree[i] >= min_degree and degree[j] >= min_degree and open_[i] and open_[j]:",
        _t("test_generate.py::test_class_iii_degree_rule"),
    ),
    Mutation(
        "A0 = sqrt(3)/2 (not /4)",
        "lmpnet/analysis/measures.py",
        "return float(np.sqrt(3.0) / 4.0 * l_tri**2)",
        "return float(np.sqrt(3.0) / 2.0 * l_tri**2)",
        _t("test_analysis_measures.py::test_regular_lattice_is_all_ones"),
    ),
    Mutation(
        "resume recomputes every realization",
        "lmpnet/run/runner.py",
        "missing = [task for task in all_tasks if task[0] not in done]",
        "missing = list(all_tasks)",
        _t(RESUME),
    ),
    Mutation(
        "plan: degrees relax first",
        "lmpnet/scene/measures.py",
        '("degrees",), ("pool",), False, "node degrees',
        '("relax", "degrees"), ("pool",), False, "node degrees',
        _t("test_scene.py::test_degrees_only_runs_no_relaxation"),
    ),
    # -- issue 18: sweeps, collapsed values, the store round trip ------------------------------
    Mutation(
        "collapsed values kept although excluded",
        "lmpnet/run/summary.py",
        "    keep = x > tol\n",
        "    keep = x > -tol\n",
        _t("test_scene_sweep.py::test_collapsed_lengths_are_left_out_of_the_ranking_and_said"),
    ),
    Mutation(
        "spawn workers import the calling script",
        "lmpnet/scheduler.py",
        'sys.modules["__main__"] = types.ModuleType("__main__")',
        'sys.modules["__main__"] = main',
        _t("test_scene_sweep.py::test_a_plain_script_without_a_main_guard_runs_workers"),
    ),
    Mutation(
        "resume compares the scene texts",
        "lmpnet/run/runner.py",
        "same_scene=lambda stored: _same_scene(stored, scene, store_path))",
        "same_scene=None)",
        _t("test_scene_sweep.py::test_resuming_compares_the_parsed_scene"),
    ),
    Mutation(
        "sweep grid varies the last key slowest",
        "lmpnet/scene/core.py",
        "for values in itertools.product(*(v for _, v in axes))]",
        "for values in itertools.product(*(v for _, v in axes[::-1]))]",
        _t("test_scene_sweep.py::test_a_sweep_is_a_grid_of_scenes_and_round_trips"),
    ),
)


def _copy_repository(target: Path) -> None:
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", ".pytest_cache", "*.h5", "*.h5.d")
    for name in COPIED:
        source = ROOT / name
        if source.is_dir():
            shutil.copytree(source, target / name, ignore=ignore)
        else:
            shutil.copy2(source, target / name)


def _environment(copy: Path) -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(copy), *filter(None, [env.get("PYTHONPATH")])])
    env["PYTHONDONTWRITEBYTECODE"] = "1"
    return env


def _check_import(copy: Path, env: dict[str, str]) -> None:
    """The copy, not the editable install, must be what ``import lmpnet`` finds."""
    out = subprocess.run([sys.executable, "-c", "import lmpnet; print(lmpnet.__file__)"],
                         cwd=copy, env=env, capture_output=True, text=True, check=True)  # fmt: skip
    found = Path(out.stdout.strip()).resolve()
    if copy.resolve() not in found.parents:
        raise SystemExit(f"import lmpnet finds {found}, not the copy in {copy}: cannot mutate")


def _pytest(copy: Path, env: dict[str, str], tests: tuple[str, ...]) -> tuple[int, str, float]:
    command = [sys.executable, "-m", "pytest", "-x", "-q", "--no-header", "-p", "no:cacheprovider",
               "-o", "addopts=", *tests]  # fmt: skip
    t0 = time.perf_counter()
    try:
        done = subprocess.run(command, cwd=copy, env=env, capture_output=True, text=True,
                              timeout=TIMEOUT)  # fmt: skip
    except subprocess.TimeoutExpired:
        return -1, "timeout", time.perf_counter() - t0
    return done.returncode, done.stdout + done.stderr, time.perf_counter() - t0


def _last_line(text: str) -> str:
    lines = [line for line in text.strip().splitlines() if line.strip()]
    return lines[-1] if lines else ""


def _apply(path: Path, mutation: Mutation) -> str:
    """Mutate ``path`` in place; return its original text."""
    original = path.read_text()
    count = original.count(mutation.pattern)
    if count != 1:
        raise SystemExit(f"{mutation.name!r}: the pattern occurs {count} times in "
                         f"{mutation.file} (expected once): update the list")  # fmt: skip
    path.write_text(original.replace(mutation.pattern, mutation.replacement))
    return original


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("words", nargs="*", help="only mutations whose name contains a word")
    parser.add_argument("--list", action="store_true", help="print the mutations and exit")
    args = parser.parse_args(argv)
    chosen = [m for m in MUTATIONS if not args.words
              or any(w.lower() in m.name.lower() for w in args.words)]  # fmt: skip
    if args.list or not chosen:
        for i, m in enumerate(chosen, 1):
            print(f"{i:2d}. {m.name} ({m.file})\n      {' '.join(m.tests)}")
        return 0 if chosen else 2
    # Ctrl-C (even when started in the background, where SIGINT is ignored) and SIGTERM unwind
    # through the finally blocks: the running pytest is killed and the copy removed.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))
    start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="lmpnet-mutations-") as folder:
        copy = Path(folder)
        _copy_repository(copy)
        env = _environment(copy)
        _check_import(copy, env)
        for m in chosen:  # every pattern is checked before anything runs
            if (copy / m.file).read_text().count(m.pattern) != 1:
                _apply(copy / m.file, m)  # raises, naming the mutation
        tests = tuple(dict.fromkeys(t for m in chosen for t in m.tests))
        code, output, seconds = _pytest(copy, env, tests)
        print(f"baseline: {len(tests)} test ids, unmutated: {_last_line(output)} ({seconds:.0f} s)")
        if code != 0:
            print(output)
            print("the named tests fail without any mutation: fix them first")
            return 2
        rows = []
        for i, m in enumerate(chosen, 1):
            path = copy / m.file
            original = _apply(path, m)
            try:
                code, output, seconds = _pytest(copy, env, m.tests)
            finally:
                path.write_text(original)
            verdict = "killed" if code != 0 else "SURVIVED"
            how = "timeout" if code == -1 else _last_line(output)
            rows.append((i, m, verdict, seconds, how))
            print(f"{i:2d}. {verdict:8s} {seconds:5.1f} s  {m.name}  [{how}]", flush=True)
    survived = [r for r in rows if r[2] == "SURVIVED"]
    print("\n| # | mutation | file | result | s |\n|---:|---|---|---|---:|")
    for i, m, verdict, seconds, _ in rows:
        print(f"| {i} | {m.name} | `{m.file}` | {verdict} | {seconds:.1f} |")
    total = time.perf_counter() - start
    print(f"\n{len(rows) - len(survived)} of {len(rows)} mutations killed, "
          f"{len(survived)} survived; {total:.0f} s in all")  # fmt: skip
    return 1 if survived else 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except KeyboardInterrupt:
        print("\ninterrupted: the working tree was never written to; the copy is removed")
        sys.exit(130)
