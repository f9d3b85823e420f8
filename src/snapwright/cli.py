"""The ``snapwright`` command line.

Every subcommand reports bad input as one line ``snapwright: <input>: <reason>``
on stderr and exits with status 2; it never shows a traceback for it.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from snapwright.errors import SnapwrightError

EXIT_BAD_INPUT = 2


def _info(args: argparse.Namespace) -> None:
    from snapwright.summary import describe, format_summary
    from snapwright.io import read_any

    summary = describe(read_any(args.file, progress=True))
    print(json.dumps(summary, indent=2) if args.json else format_summary(args.file, summary))


def _synth(args: argparse.Namespace) -> None:
    from snapwright.io import write_cloud, write_mesh
    from snapwright.synth import ScanSettings, make_building, simulate_scan

    photo_options = {"--width": args.width, "--height": args.height, "--fov": args.fov,
                     "--pixel-noise": args.pixel_noise, "--exposure": args.exposure, "--max-points": args.max_points,
                     "--occluders": args.occluders, "--white-balance": args.white_balance}
    if args.photos is not None:
        return _synth_photos(args, photo_options)
    given = [name for name, value in photo_options.items() if value is not None]
    given += [name for name, on in (("--no-distortion", args.no_distortion), ("--sun-shadows", args.sun_shadows)) if on]
    if given:
        raise SnapwrightError("applies to photos only; add --photos N", given[0])
    settings = ScanSettings(density=args.density, noise=args.noise, holes=args.holes, outliers=args.outliers,
                            scanners=args.scanners, seed=args.seed, normals=not args.no_normals)
    settings.check()
    truth = make_building(args.type, args.seed, details=not args.no_details)
    cloud = simulate_scan(truth, settings)
    if len(cloud) == 0:
        raise SnapwrightError("the scan saw no point of the building; raise --density or change --scanners", "synth")
    write_cloud(cloud, args.output)
    print(f"{args.output}: {len(cloud):,} points of a {args.type} building (seed {args.seed}, {args.scanners} scanners)")
    if args.truth:
        write_mesh(truth, args.truth)
        print(f"{args.truth}: ground truth, {len(truth.faces)} polygons")


def _synth_photos(args: argparse.Namespace, options: dict) -> None:
    from snapwright.io import write_mesh
    from snapwright.synth import make_building
    from snapwright.synth.photos import PhotoSettings, synthesize_network

    fields = {"--width": "width", "--height": "height", "--fov": "fov", "--pixel-noise": "noise",
              "--exposure": "exposure", "--max-points": "max_points", "--occluders": "occluders",
              "--white-balance": "white_balance"}
    chosen = {fields[option]: value for option, value in options.items() if value is not None}
    settings = PhotoSettings(photos=args.photos, seed=args.seed, distortion=not args.no_distortion,
                             sun_shadows=args.sun_shadows, **chosen)
    settings.check()
    if Path(args.output).exists() and not Path(args.output).is_dir():
        raise SnapwrightError("is a file; --photos writes a folder (images/, sparse/, synth.json)", args.output)
    truth = make_building(args.type, args.seed, details=not args.no_details)
    made = synthesize_network(args.type, settings, args.output, progress=sys.stderr.isatty(), truth=truth)
    summary = made.summary
    print(f"{args.output}: {summary['photos']} photos of {settings.width} x {settings.height} of a {args.type} "
          f"building (seed {args.seed}), {summary['points']:,} points with {summary['observations']:,} "
          f"observations; COLMAP text model in {Path(args.output) / 'sparse'}")
    if args.truth:
        write_mesh(truth, args.truth)
        print(f"{args.truth}: ground truth, {len(truth.faces)} polygons")


def _evaluate(args: argparse.Namespace) -> None:
    from snapwright.evaluate import evaluate_against_points, evaluate_against_reference
    from snapwright.io import read_cloud, read_mesh

    if (args.reference is None) == (args.points is None):
        raise SnapwrightError("give exactly one of --reference TRUTH or --points CLOUD", "evaluate")
    if not 100 <= args.samples <= 50_000_000:
        raise SnapwrightError(f"must be between 100 and 50000000, got {args.samples}", "--samples")
    model = read_mesh(args.model)
    if args.reference is not None:
        result = evaluate_against_reference(model, read_mesh(args.reference), samples=args.samples)
    else:
        result = evaluate_against_points(model, read_cloud(args.points, progress=True))
    print(json.dumps(result, indent=2) if args.json else _format_evaluation(result))


def _format_evaluation(result: dict) -> str:
    lines = []
    for key in ("model_to_reference", "reference_to_model", "points_to_model"):
        if key in result:
            s = result[key]
            lines.append(f"{key.replace('_', ' '):20s} min {s['min']:.6f}  mean {s['mean']:.6f}  "
                         f"rms {s['rms']:.6f}  max {s['max']:.6f}  (x diagonal)")
    lines.append(f"diagonal             {result['diagonal']:.4f}")
    lines.append(f"polygons             {result['polygons']}")
    lines.append(f"boundary edges       {result['boundary_edges']}")
    lines.append(f"non-manifold edges   {result['nonmanifold_edges']}")
    return "\n".join(lines)


def _reconstruct(args: argparse.Namespace) -> None:
    from snapwright.io import MESH_EXTENSIONS, read_cloud, write_mesh
    from snapwright.recon import ReconstructParams, reconstruct

    if Path(args.output).suffix.lower() not in MESH_EXTENSIONS:
        raise SnapwrightError(f"the model must be one of {' '.join(MESH_EXTENSIONS)}", args.output)
    params = {name: getattr(args, name) for name in ReconstructParams.HELP if getattr(args, name) is not None}
    cloud = read_cloud(args.input, voxel=args.voxel, progress=True)
    result = reconstruct(cloud, debug_dir=args.debug_dir, snap=not args.no_snap, open_ground=args.open_ground,
                         openings=not args.no_openings, **params)
    if not result.mesh.faces:
        raise SnapwrightError("no planar polygon was found; check the scale parameters with --debug-dir", args.input)
    write_mesh(result.mesh, args.output)
    report = result.report()
    if args.report:
        try:
            Path(args.report).write_text(json.dumps(report, indent=2))
        except OSError as exc:
            raise SnapwrightError(f"cannot write ({exc.strerror})", args.report) from None
    closed = ""
    if report["snapped"]:
        snapping = report["snapping"]
        lod1_reason = "too few planes for more" if not report["segments"] else "its planes gave no closed model"
        closed = (f", an LoD1 block ({lod1_reason})" if snapping["lod1"] else
                  ", watertight" if snapping["watertight"] else
                  f", not closed: {snapping['boundary_edges']} boundary / {snapping['nonmanifold_edges']} "
                  "non-manifold edges")
    print(f"{args.output}: {report['polygons']} polygons ({report['faces']} faces, {report['vertices']} vertices) "
          f"from {report['segments']} segments of {report['points']:,} points "
          f"({report['unclaimed']:,} unclaimed){closed} in {report['seconds']['total']:.1f} s")


def _project_create(args: argparse.Namespace) -> None:
    from snapwright.io import MESH_EXTENSIONS, PolygonMesh, read_any, read_cloud, read_mesh
    from snapwright.model import polygons_from_mesh
    from snapwright.io.progress import staged_progress
    from snapwright.model.project import Project
    from snapwright.recon import ReconstructParams

    output = Path(args.output)
    if output.suffix != ".snapwright":
        raise SnapwrightError("a project file ends in .snapwright", output)
    if output.exists():
        raise SnapwrightError("already exists; choose another name or remove it", output)
    params = {name: getattr(args, name) for name in ReconstructParams.HELP if getattr(args, name) is not None}
    if Path(args.cloud).suffix.lower() in MESH_EXTENSIONS and isinstance(read_any(args.cloud), PolygonMesh):
        # a model made elsewhere: its faces become the polygons to edit, with no cloud behind them
        project = Project.from_polygons(output, polygons_from_mesh(read_mesh(args.cloud)), r_max=params.get("r_max"))
        print(f"{output}: {len(project.model.polygons)} polygons imported from {args.cloud}, "
              f"{'closed' if project.closed else 'not closed'}")
        project.close()
        return
    network = _network_for_project(args)
    cloud = network.cloud if network is not None else read_cloud(args.cloud, voxel=args.voxel, progress=True)
    with staged_progress("reconstructing") as advance:
        project = Project.create(output, cloud, source=args.cloud,
                                 embed_cloud=network is not None or not args.reference_cloud, progress=advance,
                                 network=None if network is None else network.cache, **params)
    model = project.model
    print(f"{output}: {len(model.polygons)} polygons on {len(model.planes)} planes from "
          f"{len(model.segments)} segments of {len(cloud):,} points, {'closed' if project.closed else 'not closed'}")
    project.close()


class _ImportedNetwork:
    def __init__(self, cache, cloud) -> None:
        self.cache, self.cloud = cache, cloud


def _network_for_project(args: argparse.Namespace) -> "_ImportedNetwork | None":
    """A network folder or file given to ``project create``: read, with neighbourhoods and LSD
    segments computed (progress bar), and its points as the cloud to reconstruct."""
    from snapwright.io import PointCloud
    from snapwright.io.networks import network_kind, read_network
    from snapwright.io.progress import progress_bar
    from snapwright.photo.cache import prepare_network

    path = Path(args.cloud)
    if not path.is_dir() and path.suffix.lower() not in (".out", ".xml"):
        return None
    if network_kind(path) is None:
        return None if not path.is_dir() else read_network(path)   # read_network names what is missing
    network = read_network(path)
    if len(network.points) == 0:
        raise SnapwrightError("the network has no points to reconstruct", path)
    with progress_bar(len(network.shots), "line segments", enabled=sys.stderr.isatty(), unit="shot") as bar:
        cache = prepare_network(network, max_side=args.lsd_max_side, advance=bar.update)
    cloud = PointCloud(network.points.copy(), colors=None if network.colors is None else network.colors.copy())
    return _ImportedNetwork(cache, cloud)


def _network_info(args: argparse.Namespace) -> None:
    from snapwright.io.networks import read_network
    from snapwright.photo.report import format_network_report, network_report

    report = network_report(read_network(args.path))
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        print(format_network_report(report))
    for warning in report["warnings"]:
        print(f"snapwright: {args.path}: warning: {warning}", file=sys.stderr)


def _project_info(args: argparse.Namespace) -> None:
    from snapwright.model.project import Project

    project = Project.open(args.project)
    history = project.history()
    cloud = project.cloud()["points"]
    summary = {"project": str(args.project), "polygons": len(project.model.polygons),
               "planes": len(project.model.planes), "segments": len(project.model.segments),
               "points": 0 if cloud is None else int(len(cloud)), "closed": project.closed,
               "undo": len(history["undo"]), "redo": len(history["redo"]), "snapping": project.snapping}
    project.close()
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print("\n".join(f"{key:10s} {value}" for key, value in summary.items()))


def _export(args: argparse.Namespace) -> None:
    from snapwright.export import FORMATS, export, load_building

    if Path(args.output).suffix.lower() not in FORMATS:
        raise SnapwrightError(f"unknown model format; use one of {' '.join(FORMATS)}", args.output)
    building = load_building(args.model)
    export(building, args.output, crs=args.crs, offset=tuple(args.offset) if args.offset else None)
    if Path(args.model).suffix == ".snapwright":
        from snapwright.model.project import Project

        project = Project.open(args.model)
        project.note("export", {"path": str(args.output)})
        project.close()
    labels = sorted({p.label for p in building.parts})
    print(f"{args.output}: {len(building.parts)} polygons ({', '.join(labels)}), "
          f"{'closed' if building.closed else 'not closed'}")


def _unfold(args: argparse.Namespace) -> None:
    from snapwright.export import load_building
    from snapwright.export.unfold import unfold, write_pattern

    building = load_building(args.model)
    if not building.closed:
        raise SnapwrightError("the model is not closed: only a closed model folds back into a solid", args.model)
    pieces = unfold(building)
    write_pattern(pieces, args.output)
    print(f"{args.output}: {len(pieces)} pieces for {len(building.parts)} polygons")


def _serve(args: argparse.Namespace) -> None:
    import uvicorn

    from snapwright.server.app import create_app

    if not 0 <= args.port <= 65535:
        raise SnapwrightError(f"must be between 0 and 65535, got {args.port}", "--port")
    for name in ("data_root", "projects"):
        folder = getattr(args, name)
        if folder is not None and not Path(folder).is_dir():
            raise SnapwrightError("no such folder", folder)
    app = create_app(args.project, data_root=args.data_root, projects=args.projects)
    editor = " (the editor at /)" if (Path(__file__).resolve().parents[2] / "web" / "dist").is_dir() else ""
    print(f"snapwright: serving {args.project} on http://{args.host}:{args.port}{editor}", file=sys.stderr, flush=True)
    uvicorn.run(app, host=args.host, port=args.port, log_level="warning")


TEXTURE_OPTIONS = {"texels_per_metre": "--texels-per-metre", "polygons": "--polygons", "shadows": "--no-shadows"}


def _texture(args: argparse.Namespace) -> None:
    from snapwright.io.progress import staged_progress
    from snapwright.model.ops import EditError
    from snapwright.model.project import Project

    project = Project.open(args.project)
    try:
        request = {"op": "texture_polygons", "texels_per_metre": args.texels_per_metre}
        if args.polygons:
            request["polygons"] = args.polygons
        if args.no_shadows:
            request["shadows"] = False
        with staged_progress("texturing") as advance:
            try:
                result = project.apply(request, progress=advance)
            except EditError as error:   # name the command line's option, not the op's argument
                raise SnapwrightError(error.reason, TEXTURE_OPTIONS.get(error.source, error.source)) from None
        model = project.model
        asked = args.polygons or sorted(model.polygons)
        made = [pid for pid in result["changed"].get("texture", []) if pid in model.textures]
        texels = sum(model.textures[p]["width"] * model.textures[p]["height"] for p in made)
        shots = sorted({s for p in made for s in model.textures[p]["sources"]})
        unseen = [p for p in asked if p not in model.textures]
        print(f"{args.project}: {len(made)} of {len(asked)} polygons textured ({texels:,} texels at "
              f"{args.texels_per_metre:g} per metre) from {len(shots)} photos in {result['seconds']:.1f} s"
              + (f"; no photo sees polygons {', '.join(map(str, unseen[:10]))}{' ...' if len(unseen) > 10 else ''}"
                 if unseen else ""))
    finally:
        project.close()


def _demo(args: argparse.Namespace) -> None:
    from snapwright.demo import run_demo

    run_demo(Path(args.output))


def _add_reconstruct_params(parser: argparse.ArgumentParser) -> None:
    from snapwright.recon.pipeline import ReconstructParams

    parser.add_argument("--voxel", type=float, help="thin the input to one point per voxel of this size first")
    for name, text in ReconstructParams.HELP.items():
        default = getattr(ReconstructParams, name)
        kind = int if name in ("normal_neighbours", "min_points", "seed") else float
        parser.add_argument(f"--{name.replace('_', '-')}", dest=name, type=kind, default=None,
                            help=text + ("" if default is None else f" (default {default})"))


def build_parser() -> argparse.ArgumentParser:
    from snapwright.synth import BUILDING_TYPES, SCANNER_MODES

    parser = argparse.ArgumentParser(prog="snapwright", description="Clean, closed building models from scans.")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    info = commands.add_parser("info", help="what a cloud or model file holds")
    info.add_argument("file", help="a cloud (.ply .xyz .pts .txt .las .laz .e57) or a model (.obj .ply)")
    info.add_argument("--json", action="store_true", help="print one JSON object")
    info.set_defaults(run=_info)

    synth = commands.add_parser("synth", help="a synthetic scan or photo network of a parametric building, "
                                              "with its ground truth",
                                description="Make a synthetic building and simulate a laser scan of it, or "
                                            "(--photos N) photograph it: textured photos from known cameras and "
                                            "a sparse feature cloud, written as a COLMAP text model.")
    synth.add_argument("type", metavar="TYPE", help="building type: " + ", ".join(sorted(BUILDING_TYPES)))
    synth.add_argument("-o", "--output", required=True,
                       help="cloud to write (.ply .las .laz .xyz .e57 ...); with --photos, the folder to write")
    synth.add_argument("--truth", help="ground-truth model to write (.obj or .ply), faces grouped by label")
    synth.add_argument("--noise", type=float, default=0.0,
                       help="Gaussian noise, standard deviation per coordinate as a fraction of the truth's "
                            "bounding-box diagonal (default 0)")
    synth.add_argument("--density", type=float, default=300.0, help="points per square metre (default 300)")
    synth.add_argument("--holes", type=int, default=0, help="number of occlusion holes (default 0)")
    synth.add_argument("--outliers", type=float, default=0.0, help="outliers as a fraction of the points (default 0)")
    synth.add_argument("--scanners", choices=SCANNER_MODES, default="street",
                       help="street: stations along the street in front; ring: stations all around; "
                            "aerial: airborne from above; all: every surface but the ground (default street)")
    synth.add_argument("--seed", type=int, default=0, help="random seed for dimensions and scan (default 0)")
    synth.add_argument("--no-normals", action="store_true", help="leave normals out of the cloud")
    synth.add_argument("--no-details", action="store_true",
                       help="the bare volumes: no windows, doors or other openings")
    photos = synth.add_argument_group("photos", "a photogrammetric network instead of a scan: OUTPUT/images/*.jpg, "
                                      "OUTPUT/sparse/{cameras,images,points3D}.txt, OUTPUT/synth.json")
    photos.add_argument("--photos", type=int, metavar="N", help="number of photos (eye height and about one in four "
                        "from higher up, all around the building)")
    photos.add_argument("--width", type=int, help="image width in pixels (default 1024)")
    photos.add_argument("--height", type=int, help="image height in pixels (default 768)")
    photos.add_argument("--fov", type=float, help="horizontal field of view in degrees (default 60)")
    photos.add_argument("--no-distortion", action="store_true",
                        help="an ideal PINHOLE camera instead of OPENCV with mild lens distortion")
    photos.add_argument("--pixel-noise", type=float, help="standard deviation of the observations in pixels "
                        "(default 0.3)")
    photos.add_argument("--exposure", type=float, help="per-photo exposure gain uniform in [1 - E, 1 + E], "
                        "scaled down together where the brightest photo would saturate (default 0.1)")
    photos.add_argument("--white-balance", type=float, metavar="W", help="per-photo gain of each colour channel "
                        "uniform in [1 - W, 1 + W], at most 0.5 (default 0: none)")
    photos.add_argument("--occluders", type=int, metavar="K", help="K trees, parked cars and street lamps "
                        "between the photographer's path and the facades, at most 30 (default 0)")
    photos.add_argument("--sun-shadows", action="store_true", help="a seeded sun (site and time in synth.json) "
                        "25-60 degrees high, facing the front facade, with cast shadows")
    photos.add_argument("--max-points", type=int, help="at most this many sparse points (default 5000)")
    synth.set_defaults(run=_synth)

    evaluate = commands.add_parser("evaluate", help="Metro-style distances and watertightness of a model",
                                   description="Distances are relative to the reference (or cloud) diagonal.")
    evaluate.add_argument("model", help="the model to measure (.obj or .ply)")
    evaluate.add_argument("--reference", help="ground-truth model (.obj or .ply)")
    evaluate.add_argument("--points", help="a cloud to measure against the model instead of a reference")
    evaluate.add_argument("--samples", type=int, default=100_000, help="surface samples per direction (default 100000)")
    evaluate.add_argument("--json", action="store_true", help="print one JSON object")
    evaluate.set_defaults(run=_evaluate)

    recon = commands.add_parser(
        "reconstruct", help="a closed low-polygon model of a point cloud",
        description="Automatic reconstruction: normals (PCA, where the cloud has none), "
                    "planar segments (efficient RANSAC), robust planes (LMedS + least squares), "
                    "alpha-shape boundaries and straightened polygons (phase 1), then O-Snap: "
                    "adjacency search, pruning and optimization close the soup, coplanar neighbours "
                    "merge, matched vertices are welded and a ground face closes the bottom (phase 2). "
                    "Every scale parameter defaults to a value relative to the point spacing or the "
                    "bounding-box diagonal.")
    recon.add_argument("input", help="the point cloud")
    recon.add_argument("-o", "--output", required=True, help="the model to write (.obj or .ply)")
    recon.add_argument("--no-snap", action="store_true",
                       help="write the coarse polygon soup, unsnapped and open")
    recon.add_argument("--open-ground", action="store_true",
                       help="do not close the unscanned bottom with a ground face")
    recon.add_argument("--no-openings", action="store_true",
                       help="leave recessed windows and doors out of the walls (found otherwise where the "
                       "walls' points sit significantly behind their planes) and balconies out of the facades "
                       "(found otherwise as thin plates whose points face both ways)")
    recon.add_argument("--report", help="write a JSON report: counts and seconds per stage")
    recon.add_argument("--debug-dir", help="write pictures of each stage into this folder: segments, each "
                       "segment's outline and polygon, and the snapped model with its open edges in red")
    _add_reconstruct_params(recon)
    recon.set_defaults(run=_reconstruct)

    project = commands.add_parser("project", help="create or inspect a project file (.snapwright)")
    project_commands = project.add_subparsers(dest="project_command", required=True, metavar="ACTION")
    create = project_commands.add_parser(
        "create", help="reconstruct a cloud into a new project",
        description="Reconstruct the cloud automatically and store cloud, segments and model in one "
                    "SQLite project file, ready for editing (snapwright serve).")
    create.add_argument("cloud", help="the point cloud (or a model, .obj or .ply with faces, to edit as it is; or a "
                                      "photo network: a COLMAP model folder, Bundler bundle.out, Metashape XML)")
    create.add_argument("--lsd-max-side", type=int, metavar="PX",
                        help="for a photo network: detect line segments on copies of the photos at most this "
                             "many pixels on their longer side (default: full resolution)")
    create.add_argument("-o", "--output", required=True, help="the project file to make (NAME.snapwright)")
    create.add_argument("--reference-cloud", action="store_true",
                        help="keep only the cloud's path in the project instead of a copy of its points")
    _add_reconstruct_params(create)
    create.set_defaults(run=_project_create)
    show = project_commands.add_parser("info", help="what a project holds")
    show.add_argument("project", help="the project file")
    show.add_argument("--json", action="store_true", help="print one JSON object")
    show.set_defaults(run=_project_info)

    network = commands.add_parser("network", help="inspect a photogrammetric network (cameras, shots, points)")
    network_commands = network.add_subparsers(dest="network_command", required=True, metavar="ACTION")
    network_info = network_commands.add_parser(
        "info", help="shots, points, reprojection error and a check of the camera conventions",
        description="Read a COLMAP model (text or binary), a Bundler bundle.out + list.txt, an Agisoft "
                    "Metashape camera XML (+ its cloud) or Strecha .camera files and report shots, points, "
                    "the mean (per point, as COLMAP) and max reprojection error in pixels, the share of "
                    "observations in front of their camera and whether a half-pixel shift of the pixel "
                    "origin fits better (a warning if so).")
    network_info.add_argument("path", help="the network's folder or file")
    network_info.add_argument("--json", action="store_true", help="print one JSON object")
    network_info.set_defaults(run=_network_info)

    export = commands.add_parser(
        "export", help="write a project's model for CAD, GIS and BIM tools",
        description="Write the model with its semantic labels (given, or found: ground, roof, wall, "
                    "window, door) and hierarchy: OBJ + MTL, PLY (triangles with labels), glTF / GLB, "
                    "CityJSON 2.0 (.json), IFC4 (.ifc), DXF (.dxf), chosen by the output's extension.")
    export.add_argument("model", help="a project (.snapwright) or a model file (.obj, .ply)")
    export.add_argument("-o", "--output", required=True, help="the file to write: .obj .ply .gltf .glb .json .ifc .dxf")
    export.add_argument("--crs", help="coordinate reference system of the coordinates (+ offset), e.g. EPSG:7415 "
                                      "(CityJSON and IFC)")
    export.add_argument("--offset", type=float, nargs=3, metavar=("X", "Y", "Z"),
                        help="added to every coordinate: the model's origin in the reference system")
    export.set_defaults(run=_export)

    unfolding = commands.add_parser(
        "unfold", help="a cut pattern of a closed model: pieces to print, cut, fold and glue",
        description="Cut the model along a spanning tree of its faces into few flat pieces that do not "
                    "overlap; cut lines, dashed fold lines and glue tabs.")
    unfolding.add_argument("model", help="a project (.snapwright) or a closed model file (.obj, .ply)")
    unfolding.add_argument("-o", "--output", required=True, help="the pattern to write: .svg or .dxf")
    unfolding.set_defaults(run=_unfold)

    serve = commands.add_parser("serve", help="serve a project to the browser editor",
                                description="The HTTP + WebSocket API (OpenAPI schema at /docs and /openapi.json).")
    serve.add_argument("project", help="the project file")
    serve.add_argument("--host", default="127.0.0.1", help="address to listen on (default 127.0.0.1: this machine only)")
    serve.add_argument("--port", type=int, default=8000, help="port (default 8000)")
    serve.add_argument("--data-root", help="folder clients may reconstruct clouds from (default the project's folder)")
    serve.add_argument("--projects", help="folder new projects are made in (default the project's folder)")
    serve.set_defaults(run=_serve)

    texture = commands.add_parser(
        "texture", help="texture a photo project's polygons from its photos",
        description="Per texel the best photo that sees it unoccluded (by viewing angle and distance), seams "
                    "removed by Poisson blending, the model's cast shadows compensated where the photos' sun "
                    "directions are known; one undoable edit, saved in the project.")
    texture.add_argument("project", help="the project file (made from a photo network)")
    texture.add_argument("--texels-per-metre", type=float, default=200.0, help="texture resolution (default 200)")
    texture.add_argument("--no-shadows", action="store_true", help="leave cast shadows as photographed")
    texture.add_argument("--polygons", type=int, nargs="+", metavar="ID", help="only these polygons (default all)")
    texture.set_defaults(run=_texture)

    demo = commands.add_parser("demo", help="run the pipeline on a bundled synthetic building")
    demo.add_argument("-o", "--output", default="demo-output", help="folder for the results (default demo-output)")
    demo.set_defaults(run=_demo)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        args.run(args)
    except SnapwrightError as exc:
        print(f"snapwright: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as exc:  # a file system refusal the readers did not foresee
        print(f"snapwright: {exc.filename or 'file'}: {exc.strerror or exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("snapwright: interrupted", file=sys.stderr)
        return 130
    return 0


def entry_point() -> None:
    sys.exit(main())


if __name__ == "__main__":
    entry_point()
