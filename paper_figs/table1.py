"""Table 1: comparison of tumour models (``tab:comparison-of-models``), written as Markdown.

Rows: "residual stress as in experiments", "necrotic core is present", "oxygen diffusion is
modeled", "derived from thermodynamics". Columns: Shi-Lei et al. (``xue2016biochemomechanical``),
Ambrosi et al. (``ambrosi2017solid``), Walker et al. (``walker2022towards``) and the present model.

The three literature columns are typed from the paper. The *present* column is not typed in:
the residual stress is computed from the Fig. 6 runs after unloading
(:func:`residual_stress_as_in_experiments`) and the necrotic core from the Fig. 8A runs
(:func:`necrotic_core_present`), both on the two grids of the well-posed model; no oxygen
diffusion (``eq:full-sphere-gamma-R``, ``eq:full-sphere-gamma-Theta`` evolve only ``gamma_R``,
``gamma_theta``) and the derivation from thermodynamics (``eq:Dissipation-over-Jg``,
``eq:growth-law-TD-generic``) are facts of the formulation. How each entry is decided:
docs/figures.md, Table 1.

``compute`` reuses the data of Figs. 6 and 8 when given (``paper_figs.build`` passes them, see
``REQUIRES``) and computes them otherwise. ``plot`` writes ``<stem>.md`` only (``OUTPUTS``).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from symbolic.files import write_text

from . import fig6 as _fig6
from . import fig8 as _fig8
from ._common import check_quality, model_text

__all__ = ["COLUMNS", "LITERATURE", "OUTPUTS", "PAPER_PRESENT", "REQUIRES", "ROWS", "Table1Data",
           "compute", "necrotic_core_present", "plot", "residual_stress_as_in_experiments"]

#: files written by :func:`plot` (``paper_figs.build`` checks them)
OUTPUTS = (".md",)
#: figures whose data :func:`compute` reuses (keyword arguments of the same names)
REQUIRES = ("fig6", "fig8")

YES, NO = "✓", "×"
ROWS = ("residual stress as in experiments", "necrotic core is present",
        "oxygen diffusion is modeled", "derived from thermodynamics")
COLUMNS = ("Shi-Lei et al.", "Ambrosi et al.", "Walker et al.", "present")
CITATIONS = ("xue2016biochemomechanical", "ambrosi2017solid", "walker2022towards", "")
#: the literature columns, typed from the paper's Table 1 (not computed)
LITERATURE = {
    "Shi-Lei et al.": (NO, YES, YES, YES),
    "Ambrosi et al.": (YES, NO, YES, NO),
    "Walker et al.": ("only at periphery", YES, YES, NO),
}
#: the paper's printed "present" column, for comparison with the computed one only
PAPER_PRESENT = (YES, YES, NO, YES)


@dataclass(frozen=True, eq=False)
class Table1Data:
    """Data of Table 1.

    Attributes
    ----------
    rows, columns : labels; ``cells`` (4, 4) the table's entries (strings).
    present : (4,) the present model's column as booleans; ``present[0]`` and ``present[1]``
        are computed, ``present[2]`` (no oxygen diffusion) and ``present[3]`` (thermodynamics)
        are facts of the formulation.
    source : (4,) where each entry of the present column comes from.
    evidence : (4,) the numbers or the argument behind each entry.
    agrees_with_paper : (4,) whether the computed column equals the paper's.
    n6, n8 : grids (coarse, fine) of the well-posed model's Fig. 6 and Fig. 8A runs.
    unloaded_hoop_edge, unloaded_hoop_centre, unloaded_radial_max : from Fig. 6, fine grid.
    necrotic_max, necrotic_onset, body_radius : from Fig. 8A, fine grid (necrotic radius, its
        onset, and the body radius at the end of the window).
    paper_model_residual : whether the paper's model's Fig. 6 run passes the residual-stress
        check too.
    state_per_cell : ODE unknowns per cell of the Fig. 6 run.
    """

    rows: tuple
    columns: tuple
    cells: np.ndarray
    present: np.ndarray
    source: tuple
    evidence: tuple
    agrees_with_paper: np.ndarray
    n6: np.ndarray
    n8: np.ndarray
    unloaded_hoop_edge: float
    unloaded_hoop_centre: float
    unloaded_radial_max: float
    necrotic_max: float
    necrotic_onset: float
    body_radius: float
    state_per_cell: int
    paper_model_residual: bool


def residual_stress_as_in_experiments(run: _fig6.Fig6Run) -> bool:
    """The caption's definition on one unloaded Fig. 6 state: hoop stress tensile at the edge
    and compressive in the innermost living cell, radial stress compressive in every living
    cell."""
    return bool(run.unloaded_hoop_edge > 0 and run.unloaded_hoop_centre < 0
                and run.unloaded_radial_max < 0)


def necrotic_core_present(data: _fig8.Fig8Data) -> bool:
    """A necrotic core of positive radius in the well-posed model's Fig. 8A transient, on both
    grids (its onset is finite on both: :attr:`~paper_figs.fig8.WindowDifference.necrotic_onset`
    is not NaN)."""
    return bool(data.a.necrotic_max > 0 and np.isfinite(data.a_difference.necrotic_onset))


def compute(quality: str = "draft", *, fig6: _fig6.Fig6Data | None = None,
            fig8: _fig8.Fig8Data | None = None) -> Table1Data:
    """The table, its present column computed from the Fig. 6 and Fig. 8 data (computed at
    ``quality`` when not given)."""
    quality = check_quality(quality)
    fig6 = _fig6.compute(quality) if fig6 is None else fig6
    fig8 = _fig8.compute(quality) if fig8 is None else fig8
    wellposed = (fig6.wellposed_coarse, fig6.wellposed)
    residual = all(residual_stress_as_in_experiments(run) for run in wellposed)
    necrotic = necrotic_core_present(fig8)
    oxygen, thermodynamics = False, True  # facts of the formulation (docs/figures.md, Table 1)
    present = np.array([residual, necrotic, oxygen, thermodynamics])
    a, run, paper = fig8.a, fig6.wellposed, fig6.paper
    grids6 = " / ".join(str(r.n) for r in wellposed)
    paper_ok = residual_stress_as_in_experiments(paper)
    evidence = (
        (f"Fig. 6, well-posed model (N = {grids6}), unloaded: hoop stress "
         + " / ".join(f"{r.unloaded_hoop_edge:+.4f}" for r in wellposed)
         + " at the edge (tensile), "
         + " / ".join(f"{r.unloaded_hoop_centre:+.3f}" for r in wellposed)
         + " in the innermost cell (compressive); radial stress at most "
         + " / ".join(f"{r.unloaded_radial_max:.2g}" for r in wellposed)
         + " over the living cells (compressive throughout). The paper's model "
         f"(N = {paper.n}) {'passes' if paper_ok else 'fails'} the same check (edge "
         f"{paper.unloaded_hoop_edge:+.4f}, innermost living cell "
         f"{paper.unloaded_hoop_centre:+.3g}, a value that grows with N)"),
        (f"Fig. 8A, well-posed model (N = {a.n}, N = {fig8.a_difference.n[0]} differs by at "
         f"most {fig8.a_difference.necrotic:.1e} in the necrotic radius): necrotic radius up to "
         f"{a.necrotic_max:.3g} (body radius {a.radius[-1]:.3g}) from t = "
         f"{a.necrotic_onset:.2g} on (both grids), in the transient t <= {a.window:g}"),
        (f"not modelled: the state is the growth stretches gamma_R, gamma_theta only "
         f"({run.state_per_cell} unknowns per cell); no diffusing species, the nutrient supply "
         f"is the constant chemical potential mu*"),
        ("the growth law dG/dt G^-1 = K calG, K positive-definite, follows from the dissipation "
         "inequality and keeps Theta = int |G| rho_r calG : dG/dt G^-1 dX >= 0 "
         "(eq:Dissipation-over-Jg, eq:growth-law-TD-generic)"),
    )
    source = ("computed (Fig. 6, two grids)", "computed (Fig. 8A, two grids)",
              "fact of the model", "property of the formulation")
    column = tuple(YES if v else NO for v in present)
    cells = np.array([[LITERATURE[c][i] for c in COLUMNS[:-1]] + [column[i]]
                      for i in range(len(ROWS))])
    return Table1Data(
        rows=ROWS, columns=COLUMNS, cells=cells, present=present, source=source,
        evidence=evidence,
        agrees_with_paper=np.array([c == p for c, p in zip(column, PAPER_PRESENT)]),
        n6=np.array([r.n for r in wellposed]), n8=fig8.a_difference.n.copy(),
        unloaded_hoop_edge=run.unloaded_hoop_edge, unloaded_hoop_centre=run.unloaded_hoop_centre,
        unloaded_radial_max=run.unloaded_radial_max, necrotic_max=a.necrotic_max,
        necrotic_onset=a.necrotic_onset, body_radius=float(a.radius[-1]),
        state_per_cell=run.state_per_cell, paper_model_residual=paper_ok)


def markdown(data: Table1Data) -> str:
    """The table and its notes as Markdown."""
    head = [""] + [f"{c} [{k}]" if k else c for c, k in zip(data.columns, CITATIONS)]
    lines = ["# Table 1: comparison of tumour models (`tab:comparison-of-models`)", "",
             "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for row, cells in zip(data.rows, data.cells):
        lines.append("| " + " | ".join([row, *cells]) + " |")
    lines += ["", ("The three literature columns are typed from the paper. The **present** "
                   "column is filled from the checks below, not typed in:"), ""]
    for row, value, source, why, agree in zip(data.rows, data.present, data.source,
                                              data.evidence, data.agrees_with_paper):
        mark = YES if value else NO
        lines.append(f"- *{row}*: {mark} ({source}): {why}."
                     + ("" if agree else " **Differs from the paper's table.**"))
    same = bool(np.all(data.agrees_with_paper))
    verdict = "agrees with" if same else "differs from"
    lines += [
        "",
        f"The computed column {verdict} the paper's printed column ({', '.join(PAPER_PRESENT)}).",
        "",
        ("Residual stress as in experiments means tensile hoop stress at the periphery, "
         "compressive hoop stress near the core and compressive radial stress throughout, which "
         "opens a spheroid upon incision. In Walker et al. this holds only very close to the "
         "edge; in the bulk the profile is reversed (the paper's caption)."),
        "",
        (f"Both computed entries come from the well-posed model "
         f"({model_text(_fig6.parameters(well_posed=True))}, docs/numerics.md), on two grids: "
         "its states converge with the grid. The paper's model has a singular centre for sigma* != 0: its steady state "
         "has a grid-dependent resorbed core and a centre stress that grows with N (only its "
         "sign is a result), and in Fig. 8A a collapse front from the centre follows the "
         "transient and stops where the grid puts it (`paper_figs/fig6.py`, "
         "`paper_figs/fig8.py`)."),
        "",
    ]
    return "\n".join(lines)


def plot(data: Table1Data, path) -> list[Path]:
    """Write ``<path>.md``; return ``[path]``."""
    stem = Path(path)
    if stem.suffix.lower() in (".md", ".png", ".pdf"):
        stem = stem.with_suffix("")
    stem.parent.mkdir(parents=True, exist_ok=True)
    out = stem.parent / f"{stem.name}.md"
    write_text(out, markdown(data))
    return [out]
