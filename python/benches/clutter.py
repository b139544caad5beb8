"""The clutter-removal benchmark (SPEC §18, issue 45; ACCURACY.md "Clutter removal"): VGN's
train objects (../shared/data/vgn/pile and packed) in piles and packed scenes, cleared by
`graspmap plan VIEW --camera file --gripper franka-hand` with its defaults, each grasp
executed as VGN executes it; three views: noiseless from GIGA's side view, σ 0.8 mm along the
rays from a random azimuth, and GIGA's `dex` noise from its side view.

    python python/benches/clutter.py [--out target/clutter-bench] [--rounds 20]
        [--scenes pile,packed] [--noises none,0.0008,dex] [--plan-args "..."] [--workers 2]
        [--bin target/release/graspmap] [--seed 0]

writes OUT/<scene>-<noise>/attempts.csv and clutter.json, OUT/results.json, and prints the
Markdown table of ACCURACY.md: GSR and DR per scene and noise, the outcome counts, plan's
p50 / p95 and the run's minutes.
"""

import argparse
import json
import os
import pathlib
import time

import graspmap.sim as gs

ROOT = pathlib.Path(__file__).resolve().parents[2]
DATA = ROOT.parent / "shared" / "data" / "vgn"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default=ROOT / "target" / "clutter-bench", type=pathlib.Path)
    ap.add_argument("--rounds", type=int, default=20)
    ap.add_argument("--scenes", default="pile,packed")
    ap.add_argument("--noises", default="none,0.0008,dex")
    ap.add_argument("--plan-args", default="")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--bin", default=ROOT / "target" / "release" / "graspmap", type=pathlib.Path)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--figure", type=pathlib.Path, help="also draw GSR and DR per scene and noise, with the anchors, as SVG")
    a = ap.parse_args()
    results = {}
    print("| scene | noise (view) | GSR | DR | success / dropped / empty / blocked | plan p50 / p95 | minutes |")
    print("|---|---|---|---|---|---|---|")
    for scene in a.scenes.split(","):
        for noise in a.noises.split(","):
            t = time.perf_counter()
            random_view = noise not in ("none", "dex")
            run = gs.clutter(
                DATA / scene, scene=scene, rounds=a.rounds, noise=noise, random_view=random_view,
                plan_args=a.plan_args, workers=a.workers, seed=a.seed, binary=os.fspath(a.bin),
            )  # fmt: skip
            name = f"{scene}-{noise}"
            run.write(a.out / name)
            i, c = run.info, run.info["counts"]
            results[name] = {k: i[k] for k in ("gsr", "dr", "attempts", "rounds", "counts", "plan_ms")}
            view = "random azimuth" if random_view else "side view"
            print(
                f"| {scene} | {noise} ({view}) | {100 * i['gsr']:.1f} % | {100 * i['dr']:.1f} % | "
                f"{c['success']} / {c['dropped']} / {c['empty']} / {c['blocked']} of {i['attempts']} | "
                f"{i['plan_ms']['p50']:.0f} / {i['plan_ms']['p95']:.0f} ms | {(time.perf_counter() - t) / 60:.1f} |",
                flush=True,
            )
    a.out.mkdir(parents=True, exist_ok=True)
    (a.out / "results.json").write_text(json.dumps(results, indent=2))
    if a.figure:
        a.figure.write_text(svg(results))


#: Published figures (their simulators, not this harness), GSR / DR in %: GIGA's protocol
#: (dex noise, its side view) and Edge-Grasp's (a random view, Gaussian noise on the points).
ANCHORS = {
    ("pile", "dex"): [("GIGA", 69.3, 49.8), ("EquiIGD", 78.6, 78.0)],
    ("packed", "dex"): [("GIGA", 83.5, 84.3), ("EquiIGD", 97.4, 91.4)],
    ("pile", "0.0008"): [("Edge-Grasp", 89.9, 92.8), ("OrbitGrasp", 96.7, 97.9)],
    ("packed", "0.0008"): [("Edge-Grasp", 92.0, 94.8), ("OrbitGrasp", 98.3, 98.8)],
}


def svg(results: dict) -> str:
    """GSR and DR bars per scene and noise (this run's, then the anchors'), as SVG text."""
    groups = [(k.split("-", 1)[0], k.split("-", 1)[1], v) for k, v in results.items()]
    bars = []
    for scene, noise, v in groups:
        bars.append((f"{scene}, {noise}: plan", 100 * v["gsr"], 100 * v["dr"], "#3b75af"))
        for name, gsr, dr in ANCHORS.get((scene, noise), []):
            bars.append((f"{scene}, {noise}: {name}", gsr, dr, "#b0b0b0"))
    row, width = 26, 760
    h = 40 + row * len(bars)
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{h}" font-family="sans-serif" font-size="12">',
           '<text x="10" y="18" font-weight="bold">Clutter removal: GSR (upper bar) and DR (lower bar), %</text>']  # fmt: skip
    for k, (label, gsr, dr, colour) in enumerate(bars):
        y = 32 + row * k
        out.append(f'<text x="10" y="{y + 14}">{label}</text>')
        for j, value in enumerate((gsr, dr)):
            w = 4.0 * value
            out.append(f'<rect x="230" y="{y + 2 + 11 * j}" width="{w:.1f}" height="10" fill="{colour}" '
                       f'opacity="{1.0 if j == 0 else 0.6}"/>')  # fmt: skip
            out.append(f'<text x="{236 + w:.1f}" y="{y + 11 + 11 * j}" font-size="10">{value:.1f}</text>')
    out.append("</svg>")
    return "\n".join(out) + "\n"


if __name__ == "__main__":
    main()
