"""The sections of REPRODUCTION.md (examples/reproduction.py): tables and verdicts from numbers.

Every function takes the measured ``scalars`` (entry -> scalar -> values over the seeds) and
returns markdown lines; nothing here measures anything.
"""

from __future__ import annotations

import math
from itertools import pairwise

import numpy as np

from lmpnet.reproduction import PAPER_MODULUS_IV, PAPER_TABLE

COLUMNS = (  # key in PAPER_TABLE / realization(), name, decimals of the paper's, lmpnet's
    ("n_edges", "edges", 0, 1),
    ("mean_l0", "<l0> / l_tri", 4, 4),
    ("ratio", "<l1> / <l0>", 4, 4),
    ("degree", "mean degree", 2, 3),
)
READINGS = {"": "held at lattice sites", " perturbed": "held where perturbed",
            " protected": "protect_boundary"}  # fmt: skip
WHY = {
    "II": "below the bound every held ring imposes (next section)",
    "III": "lmpnet's two readings bracket it: the deletion rule at the ring is not stated",
}
LABELS = {"I": "I", "II": "II (100 %)", "III": "III (25 %)", "IV": "IV"}


def stats(values) -> tuple[float, float]:
    """Mean and standard deviation (ddof = 1; 0 for one value)."""
    v = np.asarray(values, dtype=float)
    return float(v.mean()), float(v.std(ddof=1)) if v.size > 1 else 0.0


def shown(values, decimals: int) -> str:
    """``mean ± std`` as the report prints it."""
    mean, std = stats(values)
    return f"{mean:.{decimals}f} ± {std:.{decimals}f}"


def within(paper: float, values, decimals: int) -> bool:
    """Reproduced: within 2 std of lmpnet's mean, or, with no spread, equal at the paper's
    precision (half a unit of its last digit)."""
    mean, std = stats(values)
    return abs(mean - paper) <= max(2 * std, 0.5 * 10.0**-decimals)


def mark(ok: bool) -> str:
    return "reproduced" if ok else "**not reproduced**"


def table_section(scalars: dict, args) -> list[str]:
    lines = ["", "## The appendix table (linear springs)", "",
             "lmpnet: the boundary of I-III held at its lattice sites. Reproduced: within 2 std "
             "of lmpnet's mean, or at the paper's precision where lmpnet has no spread. Where "
             "not, the reading of the boundary closest to the paper's value is named.", "",
             "| class | quantity | paper | lmpnet | verdict | closest reading tried |",
             "|---|---|---:|---:|---|---|"]  # fmt: skip
    for kind, paper in PAPER_TABLE.items():
        for key, name, decimals, ours in COLUMNS:
            values = scalars[f"{kind} harmonic"][key]
            ok = within(paper[key], values, decimals)
            closest = "" if ok else _closest(scalars, kind, key, paper[key], ours)
            lines.append(f"| {LABELS[kind]} | {name} | {paper[key]:.{decimals}f} | "
                         f"{shown(values, ours)} | {mark(ok)} | {closest} |")  # fmt: skip
    lines += ["", "Nonlinear (quartic) springs, which the paper's table does not give:", "",
              "| class | <l1> / <l0> | largest abs(l1 - l_tri) |", "|---|---:|---:|"]  # fmt: skip
    for kind in PAPER_TABLE:
        s = scalars[f"{kind} quartic"]
        deviation = f"{max(s['lattice_deviation']):.1e}" if kind == "I" else ""
        lines.append(f"| {LABELS[kind]} | {shown(s['ratio'], 4)} | {deviation} |")
    lines += reading_section(scalars)
    lines += bound_section(scalars)
    return lines


def _closest(scalars: dict, kind: str, key: str, paper: float, decimals: int) -> str:
    """The reading of the boundary whose mean is nearest ``paper``, whether it reproduces it,
    and why none does where a reason is known."""
    tried = {name: scalars[f"{kind} harmonic{suffix}"][key] for suffix, name in READINGS.items()
             if f"{kind} harmonic{suffix}" in scalars}  # fmt: skip
    why = WHY[kind] if key == "ratio" and kind in WHY else ""
    if len(tried) == 1:  # class IV: no lattice, one reading
        return why
    name = min(tried, key=lambda n: abs(stats(tried[n])[0] - paper))
    text = f"{name}: {shown(tried[name], decimals)} ({mark(within(paper, tried[name], 4))})"
    return text + (f"; {why}" if why else "")


def reading_section(scalars: dict) -> list[str]:
    lines = ["", "## Where the boundary is held: the two readings side by side", "",
             "Every node, the ring's included, is perturbed to build the initial network and "
             "its `l0` in both readings; they differ only in where the relaxation holds the ring "
             "(`boundary_at`). Class III is shown also with `protect_boundary = true` (no edge "
             "at a held node deleted). `<l1> / <l0>`, mean ± std:", "",
             "| class | law | paper | held at lattice sites (default) | held where perturbed | "
             "III, protect_boundary |", "|---|---|---:|---:|---:|---:|"]  # fmt: skip
    for law in ("harmonic", "quartic"):
        for kind in ("I", "II", "III"):
            paper = f"{PAPER_TABLE[kind]['ratio']:.4f}" if law == "harmonic" else ""
            protected = (shown(scalars[f"III {law} protected"]["ratio"], 4)
                         if kind == "III" else "")  # fmt: skip
            lines.append(f"| {LABELS[kind]} | {law} | {paper} | "
                         f"{shown(scalars[f'{kind} {law}']['ratio'], 4)} | "
                         f"{shown(scalars[f'{kind} {law} perturbed']['ratio'], 4)} | "
                         f"{protected} |")  # fmt: skip
    lattice = max(scalars["I harmonic"]["lattice_deviation"])
    perturbed = max(scalars["I harmonic perturbed"]["lattice_deviation"])
    lines += ["", f"Class I, harmonic: the largest `|l1 - l_tri|` over every bond of every "
              f"realization is {lattice:.1e} held at the lattice sites (the regular lattice, "
              f"`<l1> / <l0> = 1 / <l0>`), {perturbed:.3f} held where perturbed (a boundary "
              "layer)."]  # fmt: skip
    return lines


def bound_section(scalars: dict) -> list[str]:
    s = scalars["II harmonic"]
    l1 = np.array(s["ratio"]) * np.array(s["mean_l0"])
    paper = PAPER_TABLE["II"]["ratio"] * PAPER_TABLE["II"]["mean_l0"]
    perturbed = scalars["II harmonic perturbed"]
    l1_p = np.array(perturbed["ratio"]) * np.array(perturbed["mean_l0"])
    return ["", "## Why the class II row cannot be reproduced", "",
            f"The paper's class II gives `<l1> = {PAPER_TABLE['II']['ratio']} x "
            f"{PAPER_TABLE['II']['mean_l0']} = {paper:.4f} l_tri`. That is below a bound that "
            "holds for any spring law:", "",
            "**Bound.** With all 8485 edges present, every edge lies on exactly one maximal "
            "straight line of the lattice (three directions), and every such line runs from a "
            "held ring node to a held ring node. Along a line of `n` edges from `a` to `b` the "
            "relaxed lengths add up to at least `|x_b - x_a|` (triangle inequality). Summing "
            "over the lines, `<l1> >= (1/E) sum_lines |x_b - x_a|`, which is exactly `l_tri` "
            "with the ring at its lattice sites (`|x_b - x_a| = n l_tri`). No stiffness law, "
            "quartic term or larger held set can bring `<l1>` below it "
            "(`lmpnet.reproduction.line_bound`; `tests/test_reproduction.py` pins it for random "
            "stiffness laws, both spring laws and both readings).", "",
            f"Measured: the bound is {min(s['line_bound']):.6f} .. {max(s['line_bound']):.6f} "
            f"l_tri (lattice sites) and {min(perturbed['line_bound']):.4f} .. "
            f"{max(perturbed['line_bound']):.4f} (perturbed ring); lmpnet's class II `<l1>` is "
            f"{l1.min():.4f} .. {l1.max():.4f} (lattice) and {l1_p.min():.4f} .. "
            f"{l1_p.max():.4f} (perturbed) l_tri over the realizations, above the bound in every "
            f"realization. The paper's {paper:.4f} is not reachable with the ring held; it would "
            "need a ring that moves inwards, or fewer edges."]  # fmt: skip


def _best(ranking) -> str:
    if isinstance(ranking, str):
        return "not ranked (constant)"
    by = ranking.best_by
    figures = f"AD {by['ad']}, QQ r {by['qq']}, KS {by['ks']}"
    return f"{ranking.best} ({figures})" if len(set(by.values())) > 1 else ranking.best


def trend(values, labels) -> str:
    """``"raises"`` / ``"lowers"`` for a monotonic sequence, else where it turns (``labels``
    name the values)."""
    steps = np.sign(np.diff(values))
    if (steps > 0).all():
        return "raises"
    if (steps < 0).all():
        return "lowers"
    turn = int(np.flatnonzero(steps != steps[0])[0])  # the value where the direction changes
    first, then = ("rises", "falls") if steps[0] > 0 else ("falls", "rises")
    return f"{first} up to {labels[turn]}, then {then}"


def _ad(ranking, law: str) -> float:
    return ranking[law].ad_statistic if not isinstance(ranking, str) else math.nan


def claims_section(scalars: dict, verdict: dict, ranked: dict, args) -> list[str]:
    rows = []

    def claim(text, paper, found, test, ok):
        rows.append(f"| {text} | {paper} | {found} | {test} | {ok} |")

    deviation = max(scalars["I harmonic"]["lattice_deviation"] +
                    scalars["I quartic"]["lattice_deviation"])  # fmt: skip
    claim("class I relaxes to the uniform lengths of the unperturbed lattice", "yes",
          f"every bond within {deviation:.1e} l_tri of l_tri (both laws)",
          "largest abs(l1 - l_tri)", mark(deviation <= 1e-8))  # fmt: skip
    sweep = [verdict[f"II harmonic p={p:g}: lengths"] for p in (0.25, 0.5, 0.75)]
    sweep.append(verdict["II harmonic: lengths"])
    normal = [_ad(r, "normal") for r in sweep]
    gradual = all(b < a for a, b in pairwise(normal))
    bests = [_best(r) for r in sweep]
    claim("class II lengths: normal, approached gradually with stiffness disorder", "normal",
          "p = 25/50/75/100 %: best " + " / ".join(bests) + "; normal A² "
          + " / ".join(f"{a:.4g}" for a in normal), "AD ranking; normal A² falling with p",
          mark(all(getattr(r, "best", "") == "normal" for r in sweep) and gradual))
    sweep = [verdict[f"III harmonic f={f:g}: lengths"] for f in (0.05, 0.10, 0.15, 0.20)]
    sweep.append(verdict["III harmonic: lengths"])
    claim("class III lengths: lognormal, 'instantly' from 5 % deleted", "lognormal",
          "f = 5/10/15/20/25 %: best " + " / ".join(_best(r) for r in sweep),
          "AD ranking (QQ r, KS beside)",
          mark(all(getattr(r, "best", "") == "lognormal" for r in sweep)))
    four = verdict["IV harmonic: lengths"]
    claim("class IV lengths: exponential", "exponential", _best(four),
          "AD / QQ r / KS (collapsed bonds left out)",
          "depends on the test" if len(set(four.best_by.values())) > 1
          else mark(four.best == "exponential"))  # fmt: skip
    stretches = {k: verdict[f"{k} harmonic: stretches"] for k in ("I", "II", "III", "IV")}
    expected = {"I": "lognormal", "II": "lognormal", "III": "lognormal", "IV": "exponential"}
    claim("stretches: lognormal for I-III, exponential for IV", "as stated",
          "; ".join(f"{k}: {_best(r)}" for k, r in stretches.items()), "AD ranking",
          mark(all(getattr(r, "best", "") == expected[k] for k, r in stretches.items())))
    pores = {k: verdict[f"{k} harmonic: pores"] for k in ("II", "III", "IV")}
    ok = getattr(pores["II"], "best", "") == "normal" and all(
        getattr(pores[k], "best", "") in ("lognormal", "exponential") for k in ("III", "IV"))
    claim("pores: normal for II, lognormal/exponential for III and IV", "as stated",
          "; ".join(f"{k}: {_best(r)}" for k, r in pores.items()), "AD ranking", mark(ok))
    for law in ("harmonic", "quartic"):
        mus = [stats(scalars[f"III {law} f={f:g}"]["mu_virial"])[0] for f in DELETIONS]
        mus.append(stats(scalars[f"III {law}"]["mu_virial"])[0])
        mu0 = scalars[f"III {law}"]["mu0"][0]
        falling = all(b < a for a, b in pairwise(mus))
        claim(f"topological disorder lowers the modulus ({law})", "lowers",
              "mu/mu0 at f = 5..25 %: " + " / ".join(f"{m / mu0:.3f}" for m in mus),
              "virial, central difference", mark(falling))  # fmt: skip
    for law in ("harmonic", "quartic"):
        cells, trends = [], []
        for reading, key in (("virial", "mu_virial"), ("length-weighted", "mu_lw")):
            mus = [stats(scalars[f"II {law} dl={d:g}"][key])[0] for d in (0.0, 0.1, 0.2, 0.3)]
            mus += [stats(scalars[f"II {law}"][key])[0], stats(scalars[f"II {law} dl=0.5"][key])[0]]
            mu0 = scalars[f"II {law}"]["mu0"][0]
            trends.append(trend(mus, ["dl = 0", "0.1", "0.2", "0.3", "0.35", "0.5"]))
            cells.append(f"{reading}: " + " / ".join(f"{m / mu0:.4f}" for m in mus))
        claim(f"length disorder (at 100 % stiffness disorder) raises the modulus ({law})",
              "raises", "mu/mu0 (mean) at dl = 0 / 0.1 / 0.2 / 0.3 / 0.35 / 0.5, "
              + "; ".join(cells), "virial and length-weighted; monotonic?",
              mark(trends[0] == "raises") + f" (virial: {trends[0]}; length-weighted: "
              f"{trends[1]})")  # fmt: skip
    readings = modulus_readings(scalars, "IV", "harmonic")
    closest = min(readings, key=lambda name: abs(readings[name][0] - PAPER_MODULUS_IV))
    value, spread = readings[closest]
    claim("class IV mu / mu0 ~ 0.744", f"{PAPER_MODULUS_IV}",
          f"closest reading: {closest} = {value:.3f} ± {spread:.3f} (virial mu/mu0 = "
          f"{readings['mu / mu0 (virial)'][0]:.3f})", "every reading (table below)",
          mark(abs(value - PAPER_MODULUS_IV) <= 2 * spread) + f" under {closest}")
    return ["", "## The paper's claims", "",
            "Rankings: the four laws fitted by maximum likelihood and ranked by their "
            "Anderson-Darling excess over the 5 % critical value (`lmpnet.analysis.rank`); where "
            "AD, QQ r and KS disagree the three are named. With 10^4-10^5 values every law is "
            "rejected at 5 %: the best is the least bad. Collapsed bonds (`l1 <= 1e-6 l_tri`) and "
            "sliver pores are left out of the rankings where there are any (the JSON has both).",
            "", "| claim | paper | lmpnet | test | verdict |", "|---|---|---|---|---|",
            *rows]  # fmt: skip


DELETIONS = (0.05, 0.10, 0.15, 0.20)


def modulus_readings(scalars: dict, kind: str, law: str) -> dict[str, tuple[float, float]]:
    """Every reading of the modulus of ``kind`` under ``law``: name -> (mean, std)."""
    s = {key: np.asarray(v, dtype=float) for key, v in scalars[f"{kind} {law}"].items()}
    lattice = {key: v[0] for key, v in scalars[f"lattice {law}"].items()}
    mu0 = s["mu0"]
    ratios = {
        "mu / mu0 (virial)": s["mu_virial"] / mu0,
        "mu / (sqrt(3) k / 2) (virial)": s["mu_virial"] / (2 * mu0),
        "mu / mu_lattice (virial)": s["mu_virial"] / lattice["mu_virial"],
        "mu / mu0 (length-weighted)": s["mu_lw"] / mu0,
        "mu / mu_lattice (length-weighted)": s["mu_lw"] / lattice["mu_lw"],
        "mu_tension / mu0 (virial)": s["mu_tension_virial"] / mu0,
        "mu_tension / mu_tension,lattice (virial)": s["mu_tension_virial"]
        / lattice["mu_tension_virial"],
        "mu_tension / mu_tension,lattice (length-weighted)": s["mu_tension_lw"]
        / lattice["mu_tension_lw"],
        "affine mu of the initial network / mu0 (virial)": s["mu_affine_virial"] / mu0,
    }
    return {name: stats(v) for name, v in ratios.items()}


def modulus_section(scalars: dict) -> list[str]:
    lines = ["", "## Every reading of the shear modulus", "",
             "`mu` is the central difference of `sigma_xy` at `gamma = +-1e-3` "
             "(`lmpnet.shear.shear_modulus`), `mu0 = sqrt(3) k / 4`. Virial: the stress over "
             "the cell area; length-weighted: the paper's average over bars of unit cross "
             "section; `mu_tension`: the part from the change of tension alone, prestress "
             "removed (`lmpnet.shear.tension_modulus`); `mu_lattice`: the regular lattice "
             "(`dl = 0`) under the same reading and law; `sqrt(3) k / 2`: `mu0` of the energy "
             "written `k (dl)^2` (LAMMPS's `K`); affine: the unrelaxed initial network sheared "
             "affinely (`lmpnet.shear.affine_modulus`). Mean ± std over the realizations."]
    for law in ("harmonic", "quartic"):
        names = list(modulus_readings(scalars, "I", law))
        lines += ["", f"### {law} springs", "", "| reading | " + " | ".join(
            LABELS[k] for k in PAPER_TABLE) + " |", "|---|" + "---:|" * len(PAPER_TABLE)]
        table = {k: modulus_readings(scalars, k, law) for k in PAPER_TABLE}
        for name in names:
            cells = [f"{table[k][name][0]:.4f} ± {table[k][name][1]:.4f}" for k in PAPER_TABLE]
            lines.append(f"| {name} | " + " | ".join(cells) + " |")
    bounds = [max(v["mu_error_bound"]) for v in scalars.values()]
    residuals = [max(v["force_norm"]) for v in scalars.values()]
    lines += ["", f"Largest solver error bound of any modulus: {max(bounds):.1e} (in k); largest "
              f"interior force norm of any relaxation: {max(residuals):.1e} (ftol 1e-10)."]
    return lines
