"""Options shared by ``simulate`` and ``campaign``: the scene, the solver"""
from __future__ import annotations

import argparse


def add_scene_arguments(ap: argparse.ArgumentParser, cell: bool = True,
                        medium: bool = False) -> None:
    """Add the options of a :class:`dclab_hyperlut.solver.Scene`

    Parameters
    ----------
    ap
        The command's parser
    cell
        Also ``--radius`` and ``--emodulus`` (one cell)
    medium
        Also ``--medium`` and ``--temperature`` (an MC-PBS medium's power
        law at a temperature)
    """
    from ..solver.core.scene import Fluid, Scene
    from ..solver.core.solid_law import SOLID_LAWS
    default = Scene()
    ap.add_argument("--geometry", choices=["cylinder", "square"],
                    default=default.geometry,
                    help="the channel: cylinder (axisymmetric, radius "
                         "1.094 W/2, as HE-2D-FEM-22) or square (3D, as "
                         "HE-3D-FEM-22) (default %(default)s)")
    if cell:
        ap.add_argument("--radius", type=float, default=default.radius,
                        help="cell radius [um] (default %(default)s)")
        ap.add_argument("--emodulus", type=float, default=default.emodulus,
                        help="Young's modulus [kPa] (default %(default)s)")
    ap.add_argument("--channel-width", type=float,
                    default=default.channel_width,
                    help="channel width [um] (default %(default)s)")
    ap.add_argument("--flow-rate", type=float, default=default.flow_rate,
                    help="flow rate [uL/s] (default %(default)s)")
    fluid = ap.add_mutually_exclusive_group()
    fluid.add_argument("--viscosity", type=float, metavar="MPA_S",
                       help="Newtonian fluid of this viscosity [mPa s] "
                            "(default: the power law below)")
    fluid.add_argument("--power-law", type=float, nargs=2,
                       metavar=("M", "N"),
                       default=(Fluid().m, Fluid().n),
                       help="power-law fluid, M [Pa s^n] and N (default "
                            f"{Fluid().m} {Fluid().n}, 0.6 %% MC-PBS)")
    if medium:
        fluid.add_argument("--medium", metavar="NAME",
                           help="an MC-PBS medium, e.g. '0.49%% MC-PBS': "
                                "its power law at --temperature "
                                "(Buyukurganci 2022)")
        ap.add_argument("--temperature", type=float, metavar="DEGC",
                        help="the medium's temperature [degC] (needed "
                             "with --medium)")
    ap.add_argument("--material", choices=list(SOLID_LAWS),
                    default=default.material,
                    help="the cell's elastic law (default %(default)s; "
                         "linear-elastic: Hooke's law in the Euler-Almansi "
                         "strain, as LE-2D-FEM-19)")
    ap.add_argument("--inertia", action="store_true",
                    help="include the fluid's inertia (default: Stokes "
                         "flow, Reynolds number about 0.3)")
    add_bending_argument(ap)
    ap.add_argument("--resolution", choices=["coarse", "medium", "fine"],
                    default=default.resolution,
                    help="mesh preset: coarse (tests, a few percent off), "
                         "medium (the tables), fine (checks) (default "
                         "%(default)s)")


def scene_from_args(args: argparse.Namespace):
    """The :class:`dclab_hyperlut.solver.Scene` of the parsed options

    Raises ValueError for an invalid scene.
    """
    from ..solver.core.scene import Fluid, Scene
    if getattr(args, "medium", None) is not None:
        from ..viscosity import PowerLaw
        if args.temperature is None:
            raise ValueError("--medium needs --temperature [degC]")
        law = PowerLaw.from_medium(args.medium, args.temperature)
        fluid = Fluid("power-law", m=law.m, n=law.n)
    elif args.viscosity is not None:
        fluid = Fluid("newtonian", viscosity=args.viscosity)
    else:
        fluid = Fluid("power-law", m=args.power_law[0], n=args.power_law[1])
    cell = {key: getattr(args, key) for key in ("radius", "emodulus")
            if hasattr(args, key)}
    return Scene(geometry=args.geometry, channel_width=args.channel_width,
                 flow_rate=args.flow_rate, fluid=fluid,
                 material=args.material, inertia=args.inertia,
                 resolution=args.resolution,
                 bending=bending_from_args(args), **cell)


def add_bending_argument(ap: argparse.ArgumentParser) -> None:
    """``--bending BETA LENGTH``: the cell surface's bending stiffness
    (``Scene.bending``)"""
    ap.add_argument("--bending", type=float, nargs=2, default=None,
                    metavar=("BETA", "LENGTH"),
                    help="a bending stiffness B = BETA mu LENGTH^3 of the "
                         "cell's surface, LENGTH [um] (a declared "
                         "regulariser of the neo-Hookean cell's rear rim; "
                         "default: none)")


def bending_from_args(args: argparse.Namespace):
    """The :class:`~dclab_hyperlut.solver.core.surface_bending.SurfaceBending`
    of ``--bending`` (None without)"""
    from ..solver.core.surface_bending import SurfaceBending
    values = getattr(args, "bending", None)
    return SurfaceBending(*values) if values else None


def add_sampling_arguments(ap: argparse.ArgumentParser) -> None:
    """The radii and moduli of a campaign (``--radii``, ``--emoduli``,
    ``--r-min``, ``--r-max``, ``--e-min``, ``--e-max``)"""
    from ..solver.campaign import sampling
    for flag, default in (("--radii", sampling.NUM_RADII),
                          ("--emoduli", sampling.NUM_EMODULI)):
        what = "radii" if flag == "--radii" else "Young's moduli"
        ap.add_argument(flag, type=int, default=default, metavar="N",
                        help=f"number of {what} (default {default})")
    for flag, default, metavar, what in (
            ("--r-min", sampling.R_MIN, "UM", "smallest radius [um]"),
            ("--r-max", sampling.R_MAX, "UM", "largest radius [um]"),
            ("--e-min", sampling.E_MIN, "KPA", "softest modulus [kPa]"),
            ("--e-max", sampling.E_MAX, "KPA", "stiffest modulus [kPa]")):
        ap.add_argument(flag, type=float, default=None, metavar=metavar,
                        help=f"{what} (default {default:.4g} in a 20 um "
                             "channel at 0.04 uL/s of 0.6 %% MC-PBS, "
                             "scaled to the scene with Mietke's laws)")


def sampling_from_args(args: argparse.Namespace, scene):
    """(radii [um], moduli [kPa]) of :func:`add_sampling_arguments`, the
    ranges not given mapped to `scene`
    (:func:`dclab_hyperlut.solver.campaign.sampling.scene_ranges`)"""
    from ..solver.campaign import sampling
    r_min, r_max, e_min, e_max = (
        given if given is not None else default for given, default in zip(
            (args.r_min, args.r_max, args.e_min, args.e_max),
            sampling.scene_ranges(scene)))
    return (sampling.sample_radii(args.radii, r_min, r_max),
            sampling.sample_emoduli(args.emoduli, e_min, e_max))


def add_runner_arguments(ap: argparse.ArgumentParser) -> None:
    """Where and how a campaign runs: ``-j``, ``--scheduler``,
    ``--min-step``, ``--chord-contraction``"""
    ap.add_argument("-j", "--jobs", type=int, metavar="N",
                    help="local processes (default: number of cores)")
    ap.add_argument("--scheduler", metavar="ADDRESS",
                    help="Dask scheduler address, e.g. tcp://host:8786 "
                         "(instead of local processes; extra distributed)")
    ap.add_argument("--min-step", type=float, metavar="X",
                    help="smallest continuation step, relative change of "
                         "E (default 0.002)")
    add_chord_argument(ap)


def add_chord_argument(ap: argparse.ArgumentParser) -> None:
    """``--chord-contraction``: Newton's chord steps (solver setting)"""
    ap.add_argument("--chord-contraction", type=float, metavar="X",
                    help="chord steps in Newton's method: reuse the last "
                         "Jacobian while a step cuts the residual by X, "
                         "in [0, 1) (default 0: none; 0.25 takes about "
                         "half the time)")
