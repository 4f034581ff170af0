"""Appendix table: edges, initial mean length, relaxed over initial mean length, mean degree.

The bundled scene ``table_statistics``: for each class (II at 100 % stiffness disorder, III at
25 % deleted bonds) the mean ± standard deviation over the realizations of: the number of edges;
the initial mean bond length over ``l_tri``; the relaxed over the initial mean length,
``mean(l1) / mean(l0)`` (a ratio of means, not the mean stretch); and the mean degree ``2 E /
N`` over all nodes. Relaxed with the harmonic ("linear") law and, in a second table, the quartic
("nonlinear") one, on LAMMPS. Printed and written to ``appendix_table.md``.

    python examples/appendix_table.py [--quick] [--realizations N] [--out DIR]
"""

from __future__ import annotations

import _common

from lmpnet.statistics import ensemble_statistics, statistics_table

KINDS = ("I", "II", "III", "IV")
SCENE = "table_statistics"
TITLES = {"harmonic": "linear springs (harmonic)", "quartic": "nonlinear springs (quartic)"}


def main(argv=None) -> None:
    args = _common.parse(__doc__.splitlines()[0], argv)
    points = {(p.kind, p.law): p for p in _common.study(args, SCENE)[SCENE]}
    mode = "quick" if args.quick else "default"
    lines = [
        "# Appendix table: network statistics",
        "",
        f"Mean ± standard deviation (ddof = 1) over {args.realizations} realizations (seeds "
        f"{args.seeds[0]}..{args.seeds[-1]}), {mode} size, LAMMPS engine, boundary held, zero "
        "rest length. Relaxed / initial mean length is mean(l1) / mean(l0). Mean degree is "
        "2 E / N over all nodes, boundary included.",
    ]
    for law, title in TITLES.items():
        rows = {_common.LABELS[k]: ensemble_statistics(points[k, law].relaxed())
                for k in KINDS}  # fmt: skip
        table = statistics_table(rows)
        lines += ["", f"## {title}", "", table]
        print(f"\n{title}\n{table}")
    path = args.out / "appendix_table.md"
    path.write_text("\n".join(lines) + "\n")
    print(f"wrote {path}")
    _common.finish(args)


if __name__ == "__main__":
    main()
