"""The `brdfmix` command line. Every command has --help and --json; errors print one line and
exit with status 1 (2 for usage errors), never a traceback. A closed output pipe (`brdfmix list DB |
head`) ends the command quietly with status 141 (128 + SIGPIPE), as Unix tools do; SIGTERM unwinds
like Ctrl-C (status 130), so no temp file is left behind. Over 600 lines because every subcommand's
parser, checks and output sit side by side, one function each, sharing the error and --json handling
above them; each is short, and splitting them would scatter one command line over many files."""

import argparse
import json
import os
import sys
from pathlib import Path

import numpy as np

from .core import atomic
from .core.errors import BrdfmixError, InvalidArgument, worded
from .core.progress import ProgressBar


def _emit(args, data, text_lines):
    if args.json:
        json.dump(data, sys.stdout, indent=2, ensure_ascii=False)
        sys.stdout.write("\n")
    else:
        for line in text_lines:
            print(line)


def _open(path):
    from .core.database import open_database

    return open_database(path)


def cmd_list(args):
    db = _open(args.database)
    data = {
        "database": db.path,
        "kind": db.kind,
        "count": len(db),
        "materials": [
            {"name": n, "kind": db.kind, "category": db.material(n).category, "source": db.material(n).source}
            for n in db.names
        ],
    }
    lines = [f"{db.kind} database '{db.path}': {len(db)} materials"]
    lines += [f"  {m['name']:<40} {m['category']}".rstrip() for m in data["materials"]]
    _emit(args, data, lines)


def _table_stats(values, valid):
    mask = valid.astype(bool)
    per_channel = []
    for c, name in enumerate("RGB"):
        v = values[c][mask]
        per_channel.append(
            {
                "channel": name,
                "min": float(v.min()) if v.size else None,
                "max": float(v.max()) if v.size else None,
                "mean": float(v.mean()) if v.size else None,
            }
        )
    return {"samples": int(mask.size), "valid_samples": int(mask.sum()), "channels": per_channel}


def cmd_info(args):
    from .core.native import native

    path = os.fspath(args.file)
    db = _open(path)
    name = db.names[0] if len(db) == 1 else None
    if name is None:
        raise BrdfmixError(f"'{path}' is a database of {len(db)} materials; use 'brdfmix list' for folders")
    material = db.material(name)
    values, valid = material.table()
    data = {
        "file": path,
        "name": name,
        "kind": material.kind,
        "bytes": os.path.getsize(path),
        "grid": {"theta_h": native.THETA_H_BINS, "theta_d": native.THETA_D_BINS, "phi_d": native.PHI_D_BINS},
        **_table_stats(values, valid),
    }
    lines = [
        f"{path}: {material.kind} material '{name}', {data['bytes']} bytes",
        f"  grid 90 x 90 x 180, {data['valid_samples']} of {data['samples']} samples valid",
    ]
    lines += [
        f"  {c['channel']}: min {c['min']:.6g}  max {c['max']:.6g}  mean {c['mean']:.6g} (1/sr)"
        for c in data["channels"]
        if c["min"] is not None
    ]
    _emit(args, data, lines)


def cmd_export(args):
    db = _open(args.database)
    out = db.export(args.name, args.output, overwrite=args.force)
    _emit(
        args,
        {"database": db.path, "name": args.name, "output": os.path.abspath(out)},
        [f"wrote {out} ({args.name}, MERL .binary)"],
    )


def cmd_slices(args):
    from .core.pictures import slice_sheet

    db = _open(args.database)
    with ProgressBar("slices", enabled=not args.quiet) as bar:
        base = db.slices(args.resolution, progress=bar)
    title = (
        f"{Path(db.path).name if db.kind != 'builtin' else 'built-in'} database: image slices "
        f"(phi_d = 90 deg; theta_h across, theta_d down), {len(db)} materials"
    )
    slice_sheet(base, args.output, columns=args.columns, cell=args.cell, title=title)
    _emit(
        args,
        {
            "database": db.path,
            "kind": db.kind,
            "materials": list(base.names),
            "resolution": base.resolution,
            "rows": base.rows,
            "cols": base.cols,
            "output": os.path.abspath(args.output),
        },
        [f"wrote {args.output}: {len(base.names)} slices ({base.rows} x {base.cols})"],
    )


def _nan_to_none(a):
    a = np.asarray(a, dtype=np.float64)
    return (
        [None if not np.isfinite(v) else float(v) for v in a.ravel()]
        if a.ndim == 1
        else [_nan_to_none(row) for row in a]
    )


def _atlas_summary(atlas):
    return {
        "names": list(atlas.names_),
        "labels": atlas.labels_.tolist(),
        "k": atlas.n_clusters_,
        "method": atlas.method,
        "params": atlas.chosen_params_(),
        "silhouette_curves": {
            alg: {"k": list(range(2, 2 + len(c))), "silhouette": _nan_to_none(c)}
            for alg, c in atlas.silhouette_curves_.items()
        },
        "error_grids": {m: _nan_to_none(g) for m, g in atlas.error_grids_.items()},
        "database": atlas.database_identity_,
    }


def cmd_atlas(args):
    from .core.atlas import Atlas

    db = _open(args.database)
    atlas = Atlas(
        method=args.method,
        auto=args.auto,
        n_components=args.n_components,
        n_neighbors=args.n_neighbors,
        n_clusters=args.n_clusters,
        k_min=args.k_min,
        resolution=args.resolution,
        normalization=args.normalization,
        random_state=args.random_state,
        reduction_input=args.reduction_input,
    )
    with ProgressBar("atlas", enabled=not args.quiet) as bar:
        atlas.fit(db, progress=bar)
    atlas.save(args.output, inputs=[db.path] if db.kind != "builtin" else [])
    data = _atlas_summary(atlas)
    data["output"] = os.path.abspath(args.output)
    p = data["params"]
    lines = [
        f"wrote {args.output}: {len(atlas.names_)} materials, {p['method']} with h = {p['n_components']}, "
        f"k = {p['n_neighbors']} neighbours; {p['n_clusters']} clusters ({p['cluster_algorithm']})"
    ]
    for alg, c in atlas.silhouette_curves_.items():
        best = int(np.nanargmax(c)) + 2 if np.isfinite(c).any() else None
        lines.append(
            f"  silhouette {alg}: "
            + " ".join(f"{k}:{v:.3f}" for k, v in zip(range(2, 2 + min(len(c), 14)), c))
            + (" ..." if len(c) > 14 else "")
            + (f"  (max at k = {best})" if best else "")
        )
    for m, g in atlas.error_grids_.items():
        lines.append(f"  {m} reduction error at the chosen (h, k): {np.nanmin(g):.4g}")
    for c in range(atlas.n_clusters_):
        members = [n for n, l in zip(atlas.names_, atlas.labels_) if l == c]
        lines.append(f"  cluster {c}: " + ", ".join(members))
    _emit(args, data, lines)


def _load_atlas(args):
    """The atlas with its database: --db is required (an atlas names its database by content hash and
    never makes brdfmix open a path on its own)."""
    from .core.atlas import Atlas, describe_identity

    atlas = Atlas.load(args.atlas)
    if not args.database:
        raise InvalidArgument(
            f"'{args.atlas}' needs its database: pass --db PATH ({describe_identity(atlas.database_identity_)})"
        )
    return atlas.attach(_open(args.database))


def cmd_create(args):
    from .core.native import native

    recipe_path = args.recipe or str(Path(args.output).with_suffix(".recipe.json"))
    inputs = [args.atlas, args.database]
    atomic.check_not_input(args.output, inputs)
    atomic.check_not_input(recipe_path, inputs + [args.output])
    among = args.points is not None or args.weights is not None
    if among:
        if args.a is not None or args.b is not None or args.t is not None:
            raise InvalidArgument("give either --a, --b and --t, or --points and --weights, not both")
        if args.points is None or args.weights is None:
            raise InvalidArgument("--points and --weights go together: one weight per point")
        if args.extrapolate or args.route != "segment":
            raise InvalidArgument("--extrapolate and --route apply to --a/--b/--t, not to --points")
    elif args.a is None or args.b is None or args.t is None:
        raise InvalidArgument("give --a, --b and --t (or --points and --weights)")
    atlas = _load_atlas(args)
    if os.path.exists(args.output) and not args.force:
        raise BrdfmixError(f"'{args.output}' exists; choose another name or pass --force")
    if among:
        values, valid, info = atlas.create_among(args.points, args.weights, project_outside=args.project_outside)
        info.update(t=None, route="segment", piece=0)
    else:
        values, valid, info = atlas.create(
            args.a, args.b, args.t, extrapolate=args.extrapolate, project_outside=args.project_outside, route=args.route
        )
    native.write_merl(args.output, values, valid)
    atomic.write_json(recipe_path, info["recipe"], inputs=inputs)
    data = {
        "output": os.path.abspath(args.output),
        "recipe": os.path.abspath(recipe_path),
        "t": info["t"],
        "simplex": info["simplex"],
        "weights": info["weights"],
        "point": info["point"],
        "route": info["route"],
        "piece": info["piece"],
        "creation_space": info["creation_space"],
        "valid_samples": int(valid.astype(bool).sum()),
    }
    if among:
        data.update(points=info["points"], point_weights=info["point_weights"])
        where = ", ".join(f"{p} {w:.3g}" for p, w in zip(info["points"], info["point_weights"]))
    else:
        where = f"t = {args.t:g}"
    lines = [f"wrote {args.output} ({where}, simplex {info['simplex']}) and {recipe_path}"]
    lines += [f"  {w:8.4f}  {n}" for n, w in sorted(info["weights"].items(), key=lambda kv: -kv[1])]
    _emit(args, data, lines)


def _slice_of_table(values, valid):
    """Burley image slice on the MERL bins (phi_d = 90 deg): rows theta_d, columns theta_h."""
    return np.transpose(values[:, :, :, 90], (2, 1, 0)), valid[:, :, 90].T


def _sequence_mode(args):
    """True for a sequence among --points (--from-weights -> --to-weights), False for --a -> --b."""
    among = args.points is not None or args.from_weights is not None or args.to_weights is not None
    if among:
        if args.a is not None or args.b is not None:
            raise InvalidArgument("give either --a and --b, or --points with --from-weights and --to-weights, not both")
        if args.points is None or args.from_weights is None or args.to_weights is None:
            raise InvalidArgument("--points, --from-weights and --to-weights go together: one weight per point in each")
        if args.route != "segment":
            raise InvalidArgument(
                "--route applies to --a/--b, not to --points (the steps go straight between the weights)"
            )
    elif args.a is None or args.b is None:
        raise InvalidArgument("give --a and --b (or --points with --from-weights and --to-weights)")
    return among


def cmd_sequence(args):
    from types import SimpleNamespace

    from .core.native import native
    from .core.pictures import contact_sheet, tone_map_slice
    from .core.plots import reduced_map, rmse_plot

    out = Path(args.output)
    if out.exists() and not out.is_dir():
        raise InvalidArgument(f"output '{out}' is a file; give a folder")
    among = _sequence_mode(args)
    atlas = _load_atlas(args)
    if among:
        steps = atlas.sequence_among(
            args.points,
            args.from_weights,
            args.to_weights,
            steps=args.steps,
            adaptive=args.adaptive,
            max_rmse=args.max_rmse,
        )
    else:
        steps = atlas.sequence(
            args.a, args.b, steps=args.steps, adaptive=args.adaptive, max_rmse=args.max_rmse, route=args.route
        )
    out.mkdir(parents=True, exist_ok=True)  # only once the arguments are known to be good
    images, labels = [], []
    with ProgressBar("sequence", enabled=not args.quiet) as bar:
        for k, step in enumerate(steps):
            values, valid = atlas.sequence_material(step)
            step["file"] = f"step_{k:03d}.binary"
            native.write_merl(str(out / step["file"]), values, valid)
            rgb, ok = _slice_of_table(values, valid)
            images.append(tone_map_slice(rgb, ok))
            labels.append(f"t={step['t']:.3f}")
            bar((k + 1) / len(steps), step["file"])
    if among:
        f, g = steps[0]["point_weights"], steps[-1]["point_weights"]
        pts = atlas.interest_points(args.points, args.from_weights)[0]
        space = atlas.points_space(pts)
        ends = atlas.point(points=pts, weights=f), atlas.point(points=pts, weights=g)
        title = f"{len(steps)} materials among {', '.join(args.points)} from weights {_weights_text(f)} to {_weights_text(g)}"
        # The map's red segment: between the two weighted points (the space's own a, b otherwise).
        view = SimpleNamespace(indices=space.indices, path=space.path, p=ends[0], q=ends[1])
        where = {"points": args.points, "from_weights": f, "to_weights": g}
        recipe = atlas.points_recipe(pts, f)
    else:
        space = view = atlas.creation_space(args.a, args.b)
        title = f"{len(steps)} materials from {args.a} (t = 0) to {args.b} (t = 1) along the {args.route}"
        route = atlas.route(args.a, args.b, args.route)
        where = {"a": args.a, "b": args.b, "route": args.route, "breakpoints": [float(t) for t in route["t"]]}
        recipe = atlas.recipe(args.a, args.b, 0.0, route=args.route)
    contact_sheet(images, labels, out / "strip.png", columns=min(len(images), 17), cell=72, title=title)
    rmse_plot(steps, out / "rmse.png")
    reduced_map(atlas, view, out / "map.png", route="segment" if among else args.route)
    summary = {
        "atlas": os.path.abspath(args.atlas),
        **where,
        "steps": steps,
        "creation_space": list(space.names),
        "path": [atlas.names_[i] for i in space.path],
        "recipe": recipe,
    }
    atomic.write_json(out / "sequence.json", summary)
    r = [s["rmse"] for s in steps[1:]]
    data = {
        "output": os.path.abspath(out),
        "count": len(steps),
        "steps": steps,
        "route": "segment" if among else args.route,
        "max_rmse": max(r) if r else None,
        "simplices": len({s["simplex"] for s in steps}),
        "files": {"strip": "strip.png", "rmse": "rmse.png", "map": "map.png", "summary": "sequence.json"},
    }
    lines = [
        f"wrote {len(steps)} materials to {out} (strip.png, rmse.png, map.png, sequence.json)",
        f"  {data['simplices']} simplices; RMSE between steps: max {max(r):.4g}, mean {np.mean(r):.4g} (1/sr)",
    ]
    _emit(args, data, lines)


def _weights_text(weights):
    return "/".join(f"{w:.2f}" for w in weights)


def cmd_bake(args):
    from .core import bridge

    from .core import limits

    limits.integer("preview_size", args.preview_size, *limits.PREVIEW_SIZE)  # before any output
    db = _open(args.database)
    values, valid = db.table(args.name)
    model, ior = _fit_with_fresnel_options(values, valid, args, smith_g=args.smith_g)
    recipe = {"database": db.path, "material": args.name, "n_lobes": args.lobes, "n_bins": args.bins}
    if ior:
        recipe["fresnel_ior"] = ior
    png = os.path.join(os.fspath(args.output), args.name + ".png")
    if os.path.exists(png) and not args.force:  # before the LUT is written: a refused bake writes nothing
        raise BrdfmixError(f"'{png}' exists; choose another name or allow overwriting (--force)")
    exr, side = bridge.bake(model, args.output, args.name, recipe=recipe, overwrite=args.force)
    bridge.preview(model, values, valid, png, size=args.preview_size, title=f"{args.name}: measured | fitted (sky)")
    data = {
        "database": db.path,
        "name": args.name,
        "exr": os.path.abspath(exr),
        "json": os.path.abspath(side),
        "preview": os.path.abspath(png),
        "alphas": [float(a) for a in model["alphas"]],
        "roughness": [float(r) for r in model["roughness"]],
        "relative_error": float(model["error"]),
        "smith_g": model["smith_g"],
    }
    lines = [
        f"wrote {exr}, {side} and {png}",
        f"  {args.lobes} lobes, roughness {', '.join(f'{r:.3g}' for r in data['roughness'])}; "
        f"relative fit error {data['relative_error']:.3g}",
    ]
    _fresnel_report(model, data, lines)
    _emit(args, data, lines)


def _fit_with_fresnel_options(values, valid, args, **fit):
    """bake's and export-mtlx's fit of a database material: GGX only; with --fresnel-ior, Fresnel terms
    that both Blender's node group and MaterialX's split render (core/mtlx.py); with --fresnel-check
    too, whichever of the two fits the quick render check keeps (core/fresnel_choice.py).
    -> (model, the IOR of its Fresnel terms or 0)"""
    from .core import bridge

    fit = dict(fit, n_lobes=args.lobes, n_bins=args.bins)
    if args.fresnel_check:
        from .core import fresnel_choice

        model = fresnel_choice.fit_material(values, valid, fresnel_ior=args.fresnel_ior, **fit)
        return model, (args.fresnel_ior if model["fresnel_choice"]["picked"] == "fresnel" else 0.0)
    if not args.fresnel_ior:
        return bridge.fit_material(values, valid, **fit), 0.0
    model = bridge.fit_material(values, valid, fresnel_ior=args.fresnel_ior, fresnel_exportable=True, **fit)
    return model, args.fresnel_ior


def _fresnel_report(model, data, lines):
    """Adds the fit's Fresnel terms and the check's scores (if any) to a command's data and lines."""
    if model.get("fresnel_ior"):
        data["fresnel_ior"] = float(model["fresnel_ior"])
        lines.append(f"  each lobe with a Fresnel term of IOR {data['fresnel_ior']:g}")
    if "fresnel_choice" in model:
        c = data["fresnel_choice"] = dict(model["fresnel_choice"])
        lines.append(
            f"  Fresnel check: mean dE {c['ggx']:.3f} without the terms, {c['fresnel']:.3f} with them: "
            f"{'kept' if c['picked'] == 'fresnel' else 'dropped'}"
        )


def _mtlx_model(args, db):
    """(model, recipe, label) of export-mtlx's SOURCE: a material of the database (fitted as `bake` fits
    it) or a recipe file written by `create` (fitted as the add-on's Create Material fits it, with the
    recipe's Fresnel terms, or with --fresnel-ior's and, given --fresnel-check, the live check's pick)."""
    from .core import live

    source = args.source
    if source in db.names or not (source.lower().endswith(".json") or os.path.isfile(source)):
        values, valid = db.table(source)  # an unknown name raises "no material named ... did you mean"
        recipe = {"database": db.path, "material": source, "n_lobes": args.lobes, "n_bins": args.bins}
        model, ior = _fit_with_fresnel_options(values, valid, args)
        return model, (dict(recipe, fresnel_ior=ior) if ior else recipe), source
    try:
        with open(source, encoding="utf-8") as f:
            recipe = live.check_recipe(json.load(f))
    except ValueError as exc:
        raise BrdfmixError(f"recipe '{source}' is not JSON ({exc}); pass a file written by 'brdfmix create'") from None
    except BrdfmixError as exc:
        raise BrdfmixError(f"'{source}': {exc}") from None
    if args.atlas:
        from .core.atlas import Atlas, check_database

        atlas = Atlas.load(args.atlas, database=db)
        check_database(recipe["database"], db)
    else:
        from .core.atlas import Atlas

        atlas = Atlas.from_recipe(recipe, db)
    if args.fresnel_ior or args.fresnel_check:  # the add-on's Fresnel options, the recipe's own otherwise
        from .core import fresnel_choice

        if args.fresnel_check:
            fresnel_choice.check_ior(args.fresnel_ior, "export-mtlx --fresnel-check")
        recipe = live.with_fresnel(recipe, args.fresnel_ior)
    state = live.state_from_recipe(
        atlas, recipe, n_lobes=args.lobes, n_bins=args.bins, fresnel_check=bool(args.fresnel_check)
    )
    return state.model, state.recipe, Path(source).name


def cmd_export_mtlx(args):
    from .core import mtlx

    db = _open(args.database)
    model, recipe, label = _mtlx_model(args, db)
    out = mtlx.export(model, args.output, name=args.name, usd_path=args.usd, recipe=recipe, overwrite=args.force)
    data = {
        "database": db.path,
        "source": args.source,
        "material": out["material"],
        "mtlx": out["mtlx"],
        "lut": out["lut"],
        "sidecar": out["sidecar"],
        "usd": out["usd"],
        "alphas": [float(a) for a in model["alphas"]],
        "relative_error": float(model["error"]),
        "smith_g": model["smith_g"],
    }
    lines = [f"wrote {out['mtlx']} (material '{out['material']}' from {label}) and its LUT {out['lut']}"]
    if out["usd"]:
        lines.append(f"wrote {out['usd']} (a sphere bound to the material, referencing the .mtlx)")
    lines.append(
        f"  {len(model['alphas'])} GGX lobes, alpha {', '.join(f'{a:.3g}' for a in data['alphas'])}; "
        f"relative fit error {data['relative_error']:.3g}"
    )
    _fresnel_report(model, data, lines)
    _emit(args, data, lines)


def cmd_fidelity(args):
    from .core import fidelity

    engines = [e.strip() for e in args.engines.split(",") if e.strip()]
    materials = [m.strip() for m in args.materials.split(",") if m.strip()] if args.materials else None
    bar = None if args.quiet or args.json else ProgressBar("fidelity")
    eevee_materials = (
        [m.strip() for m in args.eevee_materials.split(",") if m.strip()] if args.eevee_materials else None
    )
    result = fidelity.run_fidelity(
        args.database,
        materials=materials,
        engines=engines,
        size=args.size,
        samples=args.samples,
        n_lobes=args.lobes,
        n_bins=args.bins,
        blender=args.blender,
        progress=bar,
        eevee_materials=eevee_materials,
        eevee_samples=args.eevee_samples,
        fresnel_ior=args.fresnel_ior,
        fresnel_exportable=args.fresnel_exportable,
    )
    if args.output:
        notes = Path(args.notes).read_text() if args.notes else None
        pictures = [m.strip() for m in args.pictures.split(",") if m.strip()] if args.pictures else None
        fidelity.write_report(result, os.fspath(args.output), notes=notes, picture_names=pictures)
    data = fidelity.public(result)
    med = data["medians"]
    lines = [
        f"{len(data['rows'])} materials, {data['blender']}, {data['size']} px, {data['samples']} samples "
        f"({data['total_seconds']} s)"
    ]
    lines += [
        f"  calibration {e}: dE {c['delta_e_mean']:.3f}, rel RMSE {c['rel_rmse']:.4f}"
        for e, c in data["calibration"].items()
    ]
    lines += [
        f"  {r['material']:<28} dE {r['fit_cycles_vs_measured_delta_e_mean']:.2f}  "
        f"rel RMSE {r['fit_cycles_vs_measured_rel_rmse']:.3f}  constant dE "
        f"{r['constant_cycles_vs_measured_delta_e_mean']:.2f}"
        for r in data["rows"]
    ]
    lines.append(
        f"  median dE {med['fit_cycles_vs_measured_delta_e_mean']:.2f} (constant colours "
        f"{med['constant_cycles_vs_measured_delta_e_mean']:.2f})"
    )
    if args.output:
        lines.append(f"wrote {args.output}")
    _emit(args, data, lines)


def _preset_lines(p):
    tags = ", ".join(p.tags)
    return f"  {p.slug:<32} {p.name:<28} {p.category:<16} {tags}".rstrip()


def cmd_presets_build(args):
    from .core import presets

    db = _open(args.database)
    with ProgressBar("presets", enabled=not args.quiet and not args.json) as bar:
        built = presets.build_library(db, args.recipes, args.output, overwrite=args.force, progress=bar)
    if args.sheet:
        presets.library_sheet(built, args.sheet, title=f"{len(built)} presets")
    _emit(
        args,
        {
            "database": db.path,
            "output": os.path.abspath(args.output),
            "count": len(built),
            "presets": [p.summary() for p in built],
        },
        [f"wrote {len(built)} presets to {args.output}"] + [_preset_lines(p) for p in built],
    )


def cmd_presets_list(args):
    from .core import presets

    errors = []
    found = [p for p in presets.list_presets(args.library, errors=errors) if not args.search or p.matches(args.search)]
    _emit(
        args,
        {
            "library": os.path.abspath(args.library),
            "count": len(found),
            "presets": [p.summary() for p in found],
            "errors": errors,
        },
        [f"{len(found)} presets in {args.library}"]
        + [_preset_lines(p) for p in found]
        + [f"  broken: {e}" for e in errors],
    )


def cmd_presets_show(args):
    from .core import presets

    p = presets.load_preset(args.preset)
    data = p.summary()
    lines = [
        f"{p.name} ({p.category}) in {p.path}",
        f"  {p.description}" if p.description else None,
        f"  tags: {', '.join(p.tags)}" if p.tags else None,
    ]
    if data["database"]:
        d, ip = data["database"], data["interest_points"]
        where = (
            f"points {ip['points']} with weights {ip['weights']}"
            if "points" in ip
            else f"t = {data['t']:g}, a = {ip['a']}, b = {ip['b']}"
        )
        lines.append(f"  recipe: {d['kind']} database '{d['path']}' (hash {d['content_hash']}), {where}")
    else:
        lines.append("  no recipe (renders, cannot be re-derived)")
    lines += [f"  {w:8.4f}  {n}" for n, w in sorted(data["weights"].items(), key=lambda kv: -kv[1])]
    for s, b in data["bakes"].items():
        lines.append(
            f"  bake {s}: roughness {', '.join(f'{r:.3g}' for r in b['roughness'])}, fit error {b['fit_error']:.3g}"
        )
    if args.verify:
        db = _open(args.verify)
        check = presets.verify(p, db)
        data["verify"] = check.to_json()
        lines.append("  re-derived from the database: " + check.describe())
        if not check.matches:
            _emit(args, data, [x for x in lines if x])
            raise BrdfmixError(f"preset '{p.name}' re-derived from '{db.path}': {check.describe()}")
    _emit(args, data, [x for x in lines if x])


def cmd_presets_export(args):
    from .core import presets

    out = presets.export_pack(args.library, args.output, overwrite=args.force)
    n = len(presets.list_presets(args.library))
    _emit(
        args,
        {"library": os.path.abspath(args.library), "output": os.path.abspath(out), "count": n},
        [f"wrote {out} ({n} presets)"],
    )


def cmd_presets_import(args):
    from .core import presets

    got = presets.import_pack(args.pack, args.output, overwrite=args.force)
    _emit(
        args,
        {
            "pack": os.path.abspath(args.pack),
            "output": os.path.abspath(args.output),
            "count": len(got),
            "presets": [p.summary() for p in got],
        },
        [f"imported {len(got)} presets into {args.output}"] + [_preset_lines(p) for p in got],
    )


def _add_fresnel_arguments(sp):
    """bake's and export-mtlx's Fresnel options (_fit_with_fresnel_options reads them)."""
    sp.add_argument(
        "--fresnel-ior",
        type=float,
        default=0.0,
        help="fit Fresnel terms of this IOR (1.01 .. 10) that Blender and MaterialX both render exactly "
        "(default 0: none)",
    )
    sp.add_argument(
        "--fresnel-check",
        action="store_true",
        help="with --fresnel-ior: fit with and without the terms and keep the fit a quick render check "
        "(24 px, brdfmix's renderer, 0.15 s) finds closer to the measurement (docs/FIDELITY.md)",
    )


def build_parser():
    from . import __version__

    p = argparse.ArgumentParser(prog="brdfmix", description="New materials from databases of measured BRDFs.")
    p.add_argument("--version", action="version", version=f"brdfmix {__version__}")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    def add(name, fn, help_text, parent=sub):
        sp = parent.add_parser(name, help=help_text, description=help_text)
        sp.add_argument("--json", action="store_true", help="machine-readable output on stdout")
        sp.set_defaults(func=fn)
        return sp

    sp = add(
        "list", cmd_list, "List the materials of a database ('builtin', 'builtin:N', a MERL folder or an NBRDF folder)."
    )
    sp.add_argument(
        "database",
        help="'builtin', 'builtin:N' (N deterministic random built-in materials), a folder, "
        "or a single .binary/.h5 file",
    )

    sp = add("info", cmd_info, "Describe one material file (.binary or .h5).")
    sp.add_argument("file")

    sp = add("export", cmd_export, "Write a material as a MERL .binary file (for Mitsuba, pbrt, BRDF Explorer).")
    sp.add_argument("database")
    sp.add_argument("name")
    sp.add_argument("-o", "--output", required=True)
    sp.add_argument("--force", action="store_true", help="replace the output file if it exists")

    sp = add("slices", cmd_slices, "Write a labelled contact sheet of the database's image slices (PNG).")
    sp.add_argument("database")
    sp.add_argument("-o", "--output", required=True, help="a .png (or .exr) path")
    sp.add_argument(
        "--resolution",
        default="native",
        help="'native' (90x90 MERL bins, default), 'uniform' (512) or "
        "'uniform N' (N = 2 .. 4096, within the memory limit BRDFMIX_MEMORY_LIMIT_GB, default 8)",
    )
    sp.add_argument("--columns", type=int, default=None, help="columns of the sheet, 1 .. 1024")
    sp.add_argument("--cell", type=int, default=128, help="pixels per slice in the sheet, 8 .. 1024")
    sp.add_argument("-q", "--quiet", action="store_true", help="no progress bar")

    sp = add(
        "atlas", cmd_atlas, "Cluster and reduce a database; write its atlas (clusters, reduced space, parameters)."
    )
    sp.add_argument("database")
    sp.add_argument("-o", "--output", required=True, help="atlas file (.npz)")
    sp.add_argument("--method", default="mds", choices=["mds", "isomap", "lle", "pca"])
    sp.add_argument(
        "--auto",
        dest="auto",
        action="store_true",
        default=True,
        help="choose n_components / n_neighbors by the thesis' sweep (default)",
    )
    sp.add_argument("--no-auto", dest="auto", action="store_false", help="use --n-components / --n-neighbors")
    sp.add_argument("--n-components", type=int, default=None)
    sp.add_argument("--n-neighbors", type=int, default=None)
    sp.add_argument("--n-clusters", type=int, default=None, help="fixed number of clusters (default: best silhouette)")
    sp.add_argument(
        "--k-min",
        type=int,
        default=7,
        help="smallest k the silhouette choice considers, >= 2 (default 7; fewer materials: best k of 2 .. N-1)",
    )
    sp.add_argument("--resolution", default="native")
    sp.add_argument("--normalization", default="zscore", choices=["zscore", "log_relative", "none"])
    sp.add_argument(
        "--reduction-input",
        default="normalized",
        choices=["normalized", "raw"],
        help="reduce the normalised features (default) or the raw slices",
    )
    sp.add_argument("--random-state", type=int, default=0, help="seed of the clustering, 0 .. 2^32-1")
    sp.add_argument("-q", "--quiet", action="store_true", help="no progress bar")

    def interest_args(sp, required=True):
        sp.add_argument("atlas", help="atlas file written by 'brdfmix atlas'")
        sp.add_argument("--a", required=required, help="interest point a: NAME or NAME=w,NAME=w,...")
        sp.add_argument("--b", required=required, help="interest point b")
        sp.add_argument(
            "--db",
            "--database",
            dest="database",
            default=None,
            metavar="PATH",
            help="the atlas' database (required; checked against the content hash the atlas records)",
        )

    def route_arg(sp):
        sp.add_argument(
            "--route",
            default="segment",
            metavar="ROUTE",
            help="segment (default: the straight segment a -> b) or path (the kNN shortest path through "
            "the intermediate database materials; t by arc length along it)",
        )

    sp = add(
        "create",
        cmd_create,
        "Create the material at s(t) = (1 - t) a + t b (or at sum_i w_i p_i of --points with --weights) "
        "as a MERL .binary (+ recipe JSON).",
    )
    interest_args(sp, required=False)
    sp.add_argument("--t", type=float, default=None, help="position between a (0) and b (1)")
    sp.add_argument(
        "--points",
        nargs="+",
        default=None,
        metavar="POINT",
        help="instead of --a/--b/--t: two or more interest points (each NAME or NAME=w,NAME=w,...)",
    )
    sp.add_argument(
        "--weights",
        nargs="+",
        type=float,
        default=None,
        metavar="W",
        help="one weight per --points entry (>= 0, normalised to sum to 1)",
    )
    sp.add_argument("-o", "--output", required=True)
    sp.add_argument("--recipe", default=None, help="recipe path (default: OUTPUT with .recipe.json)")
    sp.add_argument("--extrapolate", action="store_true", help="allow t outside [0, 1]")
    route_arg(sp)
    sp.add_argument("--project-outside", action="store_true", help="project points outside the hull onto it")
    sp.add_argument("--force", action="store_true", help="replace the output file if it exists")

    sp = add(
        "sequence",
        cmd_sequence,
        "Materials along the segment (or graph path) a -> b, or among --points from --from-weights to "
        "--to-weights: .binary files, slice strip, RMSE plot, map.",
    )
    interest_args(sp, required=False)
    route_arg(sp)
    sp.add_argument(
        "--points",
        nargs="+",
        default=None,
        metavar="POINT",
        help="instead of --a/--b: two or more interest points (each NAME or NAME=w,NAME=w,...)",
    )
    for end, what in (("from", "the first step (t = 0)"), ("to", "the last step (t = 1)")):
        sp.add_argument(
            f"--{end}-weights",
            nargs="+",
            type=float,
            default=None,
            metavar="W",
            help=f"with --points: the weights of {what}, one per point (>= 0, normalised)",
        )
    sp.add_argument("--steps", type=int, default=51, help="uniform steps, 2 .. 1001 (default 51)")
    sp.add_argument("--adaptive", action="store_true", help="choose t so consecutive RMSE stays <= --max-rmse")
    sp.add_argument("--max-rmse", type=float, default=None)
    sp.add_argument("-o", "--output", required=True, help="output folder")
    sp.add_argument("-q", "--quiet", action="store_true", help="no progress bar")

    sp = add("bake", cmd_bake, "Fit a material for Blender and write NAME.exr (LUT), NAME.json and a preview NAME.png.")
    sp.add_argument("database")
    sp.add_argument("name")
    sp.add_argument("-o", "--output", required=True, help="output folder")
    sp.add_argument(
        "--lobes",
        type=int,
        default=3,
        help="GGX lobes besides the Lambert term, 1 .. 8 (default 3, see docs/FIDELITY.md)",
    )
    sp.add_argument("--bins", type=int, default=32, help="cos(theta_o) colour bins (LUT width), 2 .. 256 (default 32)")
    sp.add_argument(
        "--smith-g",
        default="height_correlated",
        choices=["height_correlated", "separable"],
        help="Smith masking of the target Blender's GGX: height_correlated (>= 3.6), separable (<= 3.5)",
    )
    sp.add_argument("--preview-size", type=int, default=128, help="pixels per sphere of the preview, 16 .. 2048")
    _add_fresnel_arguments(sp)
    sp.add_argument("--force", action="store_true", help="replace existing output files")

    sp = add(
        "fidelity",
        cmd_fidelity,
        "Render fitted materials in background Blender and measure them against "
        "brdfmix's renderer of the measurements.",
    )
    sp.add_argument("database")
    sp.add_argument("--materials", default=None, help="comma-separated names (default: all)")
    sp.add_argument("--engines", default="cycles,eevee")
    sp.add_argument("--size", type=int, default=96, help="render size in pixels, 8 .. 4096")
    sp.add_argument("--samples", type=int, default=32, help="samples per pixel, 1 .. 65536")
    sp.add_argument("--lobes", type=int, default=3)
    sp.add_argument("--bins", type=int, default=32)
    sp.add_argument(
        "--blender",
        default="blender",
        help="Blender executable (default: blender on PATH), or a "
        "Python interpreter with PyPI's bpy module (e.g. build/venv-bpy-4.5/bin/python)",
    )
    sp.add_argument("-o", "--output", default=None, help="write a Markdown report (e.g. docs/FIDELITY.md)")
    sp.add_argument("--notes", default=None, help="a text file appended to the report's shortcomings section")
    sp.add_argument(
        "--eevee-materials",
        default=None,
        help="comma-separated names EEVEE renders (default: all; EEVEE is slow on software GL)",
    )
    sp.add_argument("--eevee-samples", type=int, default=None, help="EEVEE TAA samples (default: --samples)")
    sp.add_argument(
        "--fresnel-ior",
        type=float,
        default=0.0,
        help="fit Blender-renderable Fresnel terms of this IOR (1.01 .. 10; default 0: none)",
    )
    sp.add_argument(
        "--fresnel-exportable",
        action="store_true",
        help="with --fresnel-ior: fit the terms MaterialX can also export (the add-on's live Fresnel fit)",
    )
    sp.add_argument(
        "--pictures",
        default=None,
        help="comma-separated names shown side by side in the report (besides the three worst)",
    )
    sp.add_argument("-q", "--quiet", action="store_true", help="no progress bar")

    sp = add(
        "export-mtlx",
        cmd_export_mtlx,
        "A fitted material as a MaterialX 1.39 document (+ its LUT EXR beside it) "
        "and optionally a USD stage that binds it to a sphere.",
    )
    sp.add_argument("database")
    sp.add_argument(
        "source", metavar="NAME|RECIPE", help="a material of DATABASE, or a recipe JSON written by 'brdfmix create'"
    )
    sp.add_argument(
        "-o", "--output", required=True, help="the .mtlx file (the LUT is written beside it as STEM.exr + STEM.json)"
    )
    sp.add_argument("--usd", default=None, help="also write a USD stage (.usda/.usdc) referencing the document")
    sp.add_argument("--name", default=None, help="the material's name in the document (default: the output's stem)")
    sp.add_argument(
        "--atlas",
        default=None,
        help="with a recipe: the atlas file it was made from (default: re-derived "
        "from DATABASE with the recipe's parameters)",
    )
    sp.add_argument("--lobes", type=int, default=3, help="GGX lobes besides the Lambert term (default 3)")
    sp.add_argument("--bins", type=int, default=32, help="cos(theta_o) colour bins (LUT width, default 32)")
    _add_fresnel_arguments(sp)
    sp.add_argument("--force", action="store_true", help="replace existing output files")

    pp = sub.add_parser(
        "presets",
        help="Preset libraries: build, list, show, export and import packs.",
        description="Preset libraries: build, list, show, export and import packs.",
    )
    psub = pp.add_subparsers(dest="presets_command", required=True, metavar="ACTION")

    sp = add("build", cmd_presets_build, "Build the presets of a recipes file from a database.", psub)
    sp.add_argument("database")
    sp.add_argument("--from", dest="recipes", required=True, help="recipes JSON (format in presets/README.md)")
    sp.add_argument("-o", "--output", required=True, help="library folder")
    sp.add_argument("--sheet", default=None, help="also write a contact sheet PNG of the thumbnails")
    sp.add_argument("--force", action="store_true", help="replace existing presets")
    sp.add_argument("-q", "--quiet", action="store_true", help="no progress bar")

    sp = add("list", cmd_presets_list, "List the presets of a library folder.", psub)
    sp.add_argument("library")
    sp.add_argument("--search", default=None, help="only presets whose name, tags or category contain these words")

    sp = add("show", cmd_presets_show, "Describe one preset (a preset folder).", psub)
    sp.add_argument("preset")
    sp.add_argument(
        "--verify",
        metavar="DATABASE",
        default=None,
        help="re-derive the preset from DATABASE and compare: 'matches' when the bytes are identical or "
        "the bakes agree (alphas and LUT texels to 1e-3 relative, else renders to CIEDE2000 "
        "0.05), 'DIFFERS' (exit 1) only where the difference is visible",
    )

    sp = add("export", cmd_presets_export, "Write a library folder as a preset pack (zip).", psub)
    sp.add_argument("library")
    sp.add_argument("-o", "--output", required=True, help="pack .zip")
    sp.add_argument("--force", action="store_true", help="replace the output file if it exists")

    sp = add("import", cmd_presets_import, "Import a preset pack (zip) into a library folder (validated first).", psub)
    sp.add_argument("pack")
    sp.add_argument("-o", "--output", required=True, help="library folder")
    sp.add_argument("--force", action="store_true", help="replace presets that exist")
    return p


# API parameters whose command-line option has another name (the option's dest); the rest are looked
# up by their own name among the command's options.
API_TO_DEST = {"overwrite": "force", "n_bins": "bins", "n_lobes": "lobes", "usd_path": "usd"}


def _command_parser(parser, args):
    """The parser of the command that ran (the presets action for `presets ...`)."""
    chain = [args.command] + ([args.presets_command] if args.command == "presets" else [])
    for name in chain:
        sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
        parser = sub.choices[name]
    return parser


def _flag_words(parser, args):
    """words(name, value) for core.errors.worded: an API parameter as this command's option
    ('--extrapolate' for extrapolate=True, '--n-components' for n_components), None if it has none."""
    command = _command_parser(parser, args)

    def words(name, value):
        dest = API_TO_DEST.get(name, name)
        for action in command._actions:
            if action.dest == dest and action.option_strings:
                flag = action.option_strings[0]
                return flag if value is None or action.nargs == 0 else f"{flag} {value}"
        return None

    return words


def _quiet_stdout():
    """After a closed pipe: later writes (and the interpreter's final flush) go nowhere."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError):
        pass


def main(argv=None):
    parser = build_parser()
    args = parser.parse_args(argv)
    atomic.handle_termination()
    try:
        args.func(args)
        sys.stdout.flush()
    except BrokenPipeError:
        _quiet_stdout()
        return 141
    except (BrdfmixError, OSError, ValueError, MemoryError) as exc:
        text = worded(exc, _flag_words(parser, args)).strip()
        msg = text.splitlines()[0] if text else exc.__class__.__name__
        command = args.command + (f" {args.presets_command}" if args.command == "presets" else "")
        print(f"brdfmix {command}: error: {msg}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"brdfmix {args.command}: interrupted", file=sys.stderr)
        return 130
    return 0


if __name__ == "__main__":
    sys.exit(main())
