"""Command line: ``python -m renderer render ...`` and ``python -m renderer contact-sheet ...``,
of the built-in head or, with ``--head``, of the researcher's own mesh (:mod:`renderer.mesh`).

Heavy imports (pyrender, OpenGL) happen inside the commands, so ``--help`` is instant.
"""

import argparse
import sys
from pathlib import Path

# renderer.mesh.AXES and UNITS_M's keys, spelled out so that --help does not import trimesh.
AXES = ("+x", "-x", "+y", "-y", "+z", "-z")
UNITS = ("m", "cm", "mm")


def load_motion_file(path: Path):
    """A :class:`synthesis.motion.maths.Motion` from .npz, .csv or .bvh through
    ``synthesis.motion.files.load_motion``. Raises FileNotFoundError or ValueError naming the file."""
    from synthesis.motion.files import load_motion

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no such motion file: {path}")
    return load_motion(path)


def _add_head_options(command) -> None:
    """--head and the choices that place it (see :mod:`renderer.mesh` for the defaults)."""
    command.add_argument(
        "--head", type=Path, help="your own head mesh (.glb, .gltf, .obj, .ply); default: built-in"
    )
    command.add_argument(
        "--pivot",
        type=float,
        nargs=3,
        metavar=("X", "Y", "Z"),
        help="the point the head turns about (top of the neck), in the mesh's coordinates and "
        "units; default: a quarter of its height above its lowest point, centred",
    )
    command.add_argument(
        "--up",
        choices=AXES,
        help="the mesh's axis towards the top of the head (write a negative one as --up=-z); "
        "default: the longest",
    )
    command.add_argument(
        "--facing",
        choices=AXES,
        help="the mesh's axis the face looks along (as --facing=-y); default: +z, or -y when "
        "up is z",
    )
    command.add_argument(
        "--head-units", choices=UNITS, default="m", help="the mesh's length unit (default: m)"
    )


def _load_head(args, parser):
    """The HeadMesh that --head names, placed by --pivot, --up and --facing, with its report
    printed; None for the built-in head. Raises MeshError or ValueError naming the problem."""
    placing = [f"--{n}" for n in ("pivot", "up", "facing") if getattr(args, n) is not None]
    if args.head is None:
        if placing or args.head_units != "m":
            parser.error(f"{', '.join(placing) or '--head-units'} needs --head")
        return None
    from renderer.mesh import load_head

    head = load_head(
        args.head, pivot=args.pivot, up=args.up, facing=args.facing, units=args.head_units
    )
    print(head.report)
    return head


def _render(args, parser) -> int:
    from tqdm import tqdm

    from renderer.clip import render_clip
    from renderer.render import RenderSettings

    suffix = args.out.suffix.lstrip(".")
    if suffix not in ("mp4", "webm"):
        parser.error(f"--out must end in .mp4 or .webm, got {args.out}")
    formats = [suffix] + (["webm"] if args.webm and suffix != "webm" else [])
    if args.audio is not None and not args.audio.is_file():
        parser.error(f"--audio: no such file: {args.audio}")
    try:
        motion = load_motion_file(args.motion)
        settings = RenderSettings(size_px=args.size, translations=args.translations)
        head = _load_head(args, parser)
    except (FileNotFoundError, ValueError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    with tqdm(total=motion.n_frames, unit="frame", desc=args.motion.name) as bar:
        clip = render_clip(
            motion,
            args.out.parent,
            audio=args.audio,
            stem=args.out.stem,
            formats=formats,
            settings=settings,
            progress=lambda done, total: bar.update(done - bar.n),
            head=head,
        )
    for path in clip.files:
        print(path)
    return 0


def _contact_sheet(args, parser) -> int:
    from renderer.contact_sheet import make_contact_sheet

    try:
        head = _load_head(args, parser)
    except ValueError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    print(make_contact_sheet(args.out, n_columns=args.columns, head=head))
    return 0


def cli(argv=None) -> None:
    parser = argparse.ArgumentParser(prog="python -m renderer", description=__doc__)
    commands = parser.add_subparsers(dest="command", required=True)

    render = commands.add_parser("render", help="render a motion file to video")
    render.add_argument("motion", type=Path, help="motion file: .npz, .csv or .bvh")
    render.add_argument("--audio", type=Path, help="audio to mux in (WAV); cut or padded to fit")
    render.add_argument("--out", type=Path, required=True, help="output video, .mp4 or .webm")
    render.add_argument("--webm", action="store_true", help="also write a VP9 .webm beside it")
    render.add_argument("--size", type=int, default=480, help="frame width and height in pixels")
    render.add_argument(
        "--translations", action="store_true", help="apply tx, ty, tz (default: rotations only)"
    )
    _add_head_options(render)
    render.set_defaults(run=_render)

    sheet = commands.add_parser("contact-sheet", help="grid of frames from a nod and a shake")
    sheet.add_argument("--out", type=Path, default=Path("docs/contact_sheet.png"), help="PNG path")
    sheet.add_argument("--columns", type=int, default=6, help="frames per row")
    _add_head_options(sheet)
    sheet.set_defaults(run=_contact_sheet)

    args = parser.parse_args(argv)
    if getattr(args, "size", 480) < 16 or getattr(args, "size", 480) % 2:
        parser.error(f"--size must be an even number of pixels >= 16, got {args.size}")
    sys.exit(args.run(args, parser))
