"""``simulate``: one run of the full spheroid (:func:`spheroid.solver.simulate`)."""

from __future__ import annotations

from spheroid.methods import METHODS
from spheroid.presets import PRESETS
from spheroid.scenarios import FIG6
from symbolic.errors import N_MAX

from ._common import (
    FIGURE_EXTENSIONS,
    add_accuracy,
    add_json,
    add_model_variants,
    count,
    emit,
    flag_lines,
    model_kwargs,
    output_file,
    save_figure,
)

__all__ = ["register"]


def _simulate(args) -> None:
    from spheroid.parameters import SpheroidParameters
    from spheroid.solver import simulate

    params = SpheroidParameters(mu=args.mu, chi=args.chi, sigma=args.sigma, kappa=args.kappa,
                                load=args.load, **model_kwargs(args))
    run = simulate(params, n=args.n, t_end=args.t_end, g0=args.g0, noise=args.noise,
                   seed=args.seed, method=args.method, rtol=args.rtol, atol=args.atol,
                   accuracy=args.accuracy, progress=not args.json)
    payload = run.as_dict()
    if args.plot:
        save_figure(run.plot()[0].figure, args.plot, title="sizecontrol simulate", params=params)
        payload["plot"] = args.plot
    if args.save:
        payload["save"] = run.save(args.save)

    def table(p):
        lines = [f"spheroid: mu={args.mu:g} chi={args.chi:g} sigma={args.sigma:g} "
                 f"kappa={args.kappa:g} p_ext={args.load:g}, n={p['n']}, {args.method}, "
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


def register(sub) -> None:
    """Add ``simulate`` to the ``sizecontrol`` subparsers ``sub``; its defaults are the paper's
    Fig. 6 scenario (:data:`spheroid.scenarios.FIG6`)."""
    fig6 = FIG6.params
    p = sub.add_parser("simulate", help="simulate the growing spheroid (full model)")
    p.add_argument("--mu", type=float, default=fig6.mu,
                   help=f"chemical potential mu* (default {fig6.mu:g})")
    p.add_argument("--chi", type=float, default=fig6.chi,
                   help=f"growth penalty (default {fig6.chi:g})")
    p.add_argument("--sigma", type=float, default=fig6.sigma, help="deviatoric homeostatic stress "
                   f"sigma* (default {fig6.sigma:g})")
    p.add_argument("--kappa", type=float, default=fig6.kappa,
                   help=f"bulk/shear modulus (default {fig6.kappa:g})")
    p.add_argument("--load", type=float, default=fig6.load, help="external pressure p_ext, < 0 "
                   f"compresses (default {fig6.load:g})")
    p.add_argument("--n", type=count(8, N_MAX), default=None, help=f"grid cells (8 to {N_MAX}; "
                   "default from "
                   "--accuracy: " + " / ".join(str(s.n) for s in PRESETS.values()) + ")")
    add_accuracy(p, "preset of grid and tolerances (default: default)")
    p.add_argument("--t-end", type=float, default=FIG6.t_end, help="end time (default "
                   f"{FIG6.t_end:g}; the run stops earlier at a decided outcome)")
    p.add_argument("--g0", type=float, default=1.0, help="initial |G| (default 1)")
    p.add_argument("--noise", type=float, default=0.0, help="amplitude of smooth initial noise "
                   "in log gamma (default 0)")
    p.add_argument("--seed", type=int, default=None, help="seed of the noise (required with "
                   "--noise)")
    p.add_argument("--method", default=METHODS[0], choices=METHODS,
                   help=f"integrator (default {METHODS[0]}: growth and equilibrium solved "
                   "together)")
    p.add_argument("--rtol", type=float, default=None, help="relative tolerance (default from "
                   "--accuracy)")
    p.add_argument("--atol", type=float, default=None, help="absolute tolerance (default from "
                   "--accuracy)")
    add_model_variants(p, core_radius=fig6.core_radius)
    p.add_argument("--plot", type=output_file(*FIGURE_EXTENSIONS), default=None,
                   help="also draw the four panels into this file (PNG, PDF, SVG, ...)")
    p.add_argument("--save", type=output_file(".npz"), default=None,
                   help="also save the run to this .npz file (format: spheroid.io)")
    add_json(p)
    p.set_defaults(handler=_simulate)
