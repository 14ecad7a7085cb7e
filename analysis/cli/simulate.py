"""``simulate``: one run of the full spheroid (:func:`spheroid.solver.simulate`)."""

from __future__ import annotations

import dataclasses

from spheroid.integrate.options import RunOptions

from ._common import FIGURE_EXTENSIONS, add_json, emit, flag_lines, output_file, save_figure
from .fields import add_fields, field_values

__all__ = ["register"]


def _simulate(args) -> None:
    from spheroid.model.parameters import SpheroidParameters
    from spheroid.solver import simulate

    params = SpheroidParameters(**field_values(SpheroidParameters, args))
    options = RunOptions(**field_values(RunOptions, args, RUN_FLAGS))
    run = simulate(params, options, g0=args.g0, noise=args.noise, seed=args.seed,
                   progress=not args.json)
    payload = run.as_dict()
    if args.plot:
        save_figure(run.plot()[0].figure, args.plot, title="sizecontrol simulate", params=params)
        payload["plot"] = args.plot
    if args.save:
        payload["save"] = run.save(args.save)

    def table(p):
        lines = [f"spheroid: mu={args.mu:g} chi={args.chi:g} sigma={args.sigma:g} "
                 f"kappa={args.kappa:g} p_ext={args.load:g}, n={p['n']}, {run.method}, "
                 f"{p['provenance']['model']}",
                 f"outcome: {p['outcome']} at t = {p['t_final']:.6g} ({p['reason']})",
                 f"volume ratio V/V0: {p['volume_ratio']:.10g}",
                 f"hoop stress at the edge: {p['hoop_stress_edge']:.6g}",
                 f"radial stress at the centre (innermost living cell): "
                 f"{p['radial_stress_centre']:.6g}",
                 f"unloaded hoop stress: edge {p['unloaded']['hoop_stress_edge']:.6g}, "
                 f"centre {p['unloaded']['hoop_stress_centre']:.6g}",
                 f"necrotic core, largest radius: {p['necrotic_core_max_radius']:.6g}",
                 f"resorbed core: {p['resorbed_cells']} cells, initial radius "
                 f"{p['resorbed_core_radius']:.4g}",
                 f"wall time: {p['seconds']:.3g} s"]
        lines.extend(flag_lines(p["not_grid_converged"]))
        if "plot" in p:
            lines.append(f"plot: {p['plot']}")
        if "save" in p:
            lines.append(f"saved: {p['save']}")
        return "\n".join(lines)

    emit(payload, args.json, table, params=params)


#: the run options that ``simulate`` takes as flags
RUN_FLAGS = ("n", "accuracy", "t_end", "method", "kernels", "rtol", "atol", "max_steps")


def register(sub) -> None:
    """Add ``simulate`` to the ``sizecontrol`` subparsers ``sub``; its defaults are those of
    :class:`~spheroid.model.parameters.SpheroidParameters` (the paper's Fig. 6 scenario) and
    :class:`~spheroid.integrate.options.RunOptions`, the same as in Python."""
    from spheroid.model.parameters import SpheroidParameters

    p = sub.add_parser("simulate", help="simulate the growing spheroid (full model)")
    add_fields(p, SpheroidParameters, [f.name for f in dataclasses.fields(SpheroidParameters)])
    add_fields(p, RunOptions, RUN_FLAGS)
    p.add_argument("--g0", type=float, default=1.0, help="initial |G| (default 1)")
    p.add_argument("--noise", type=float, default=0.0, help="amplitude of smooth initial noise "
                   "in log gamma (default 0)")
    p.add_argument("--seed", type=int, default=None, help="seed of the noise (required with "
                   "--noise)")
    p.add_argument("--plot", type=output_file(*FIGURE_EXTENSIONS), default=None,
                   help="also draw the four panels into this file (PNG, PDF, SVG, ...)")
    p.add_argument("--save", type=output_file(".npz"), default=None,
                   help="also save the run to this .npz file (format: spheroid.results.io)")
    add_json(p)
    p.set_defaults(handler=_simulate)
