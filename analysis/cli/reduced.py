"""``regions``, ``fixed-points`` and ``diagrams``: the exact reduced models (:mod:`analysis.reduced`)."""

from __future__ import annotations

from spheroid.model.parameters import SpheroidParameters

from ._common import (
    Concatenate,
    add_csv,
    add_json,
    emit,
    fmt,
    number_or_range,
    output_folder,
    write_csv,
)

__all__ = ["register"]


def _model(args):
    from analysis.reduced.model import ReducedModel

    kwargs = {}
    if args.kappa is not None:
        kwargs["kappa"] = args.kappa
    if args.load is not None:
        kwargs["load"] = args.load
    return ReducedModel(args.model, **kwargs)


def _regions(args) -> None:
    from analysis.reduced.regions import regions

    model = _model(args)
    diagram = regions(model, args.chi)
    payload = {"model": model.model, "c_hat": model.c_hat, "rows": diagram.rows()}
    if args.csv:
        payload["csv"] = write_csv(args.csv, diagram.to_records())

    def table(p):
        lines = [f"{model.describe()}: c_hat = {fmt(p['c_hat'])}",
                 f"{'chi':>12} {'mu_collapse':>18} {'mu_unbounded':>18}"]
        lines += [f"{fmt(r['chi']):>12} {fmt(r['mu_collapse']):>18} "
                  f"{fmt(r['mu_unbounded']):>18}" for r in p["rows"]]
        if "csv" in p:
            lines.append(f"csv: {p['csv']}")
        return "\n".join(lines)

    emit(payload, args.json, table)


def _fixed_points(args) -> None:
    from analysis.reduced.fixed_points import fixed_points

    model = _model(args)
    result = fixed_points(model, args.chi, args.mu)
    payload = result.as_dict()

    def table(p):
        lines = [f"{model.describe()}, chi = {fmt(args.chi)}, mu = {fmt(args.mu)}",
                 f"regime: {p['regime']}", f"final size |G|: {fmt(p['final_size'])}",
                 f"{'|G|':>22} {'stability':>10}"]
        lines += [f"{fmt(fp['g']):>22} {'stable' if fp['stable'] else 'unstable':>10}"
                  for fp in p["fixed_points"]]
        if p["regime"] == "size_control":
            lines.append(f"initial sizes below {fmt(result.collapse_threshold)} collapse")
        return "\n".join(lines)

    emit(payload, args.json, table)


def _diagrams(args) -> None:
    from analysis.reduced.diagrams import draw_reduced_diagrams

    written = draw_reduced_diagrams(args.out, quiet=args.json)
    emit({"files": [str(p) for p in written]}, args.json,
         lambda p: "\n".join(f"wrote {f}" for f in p["files"]))


def _add_model_flags(p, *, many_chi: bool) -> None:
    p.add_argument("--model", choices=("none", "bar", "sphere"), default="sphere",
                   help="reduced model (default: sphere)")
    defaults = SpheroidParameters()
    p.add_argument("--kappa", type=float, default=None,
                   help=f"bulk/shear modulus (default {defaults.kappa:g}, as in the full model)")
    p.add_argument("--load", type=float, default=None,
                   help="F_ext for the bar, p_ext for the sphere; < 0 compresses (default "
                   f"{defaults.load:g}, as in the full model)")
    if many_chi:
        p.add_argument("--chi", type=number_or_range, nargs="+", action=Concatenate,
                       required=True, metavar="CHI", help="growth penalties: values, or ranges "
                       "START:STOP:STEP with the stop included (0:10:0.5)")
        add_csv(p)
    else:
        p.add_argument("--chi", type=float, required=True, help="growth penalty")
    add_json(p)


def register(sub) -> None:
    """Add the reduced-model subcommands to the ``sizecontrol`` subparsers ``sub``."""
    p = sub.add_parser("regions", help="analytic phase boundaries of a reduced model")
    _add_model_flags(p, many_chi=True)
    p.set_defaults(handler=_regions)

    p = sub.add_parser("fixed-points", help="fixed points, stability and final size")
    _add_model_flags(p, many_chi=False)
    p.add_argument("--mu", type=float, required=True, help="chemical potential mu*")
    p.set_defaults(handler=_fixed_points)

    p = sub.add_parser("diagrams", help="draw the analytic diagrams of the three reduced models")
    p.add_argument("--out", type=output_folder, default="figures",
                   help="output folder (default: figures)")
    add_json(p)
    p.set_defaults(handler=_diagrams)
