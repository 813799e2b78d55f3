#!/usr/bin/env python3
"""Prints issue 16's occlusion table (docs/stream.md) from the JSON that occlusion_figures.sh wrote."""
import json, os, sys

W = sys.argv[1]
VIEWS = [("sibenik_out", "sibenik", "outside"), ("sibenik_in", "sibenik", "inside"),
         ("sponza_out", "sponza", "outside"), ("sponza_in", "sponza", "inside"),
         ("conference_out", "conference", "outside"), ("conference_in", "conference", "inside")]


def load(name):
    p = os.path.join(W, name)
    return json.load(open(p)) if os.path.exists(p) else None


def ms(x):
    return f"{1000 * x:.1f}"


print("| scene | view | frame | stream triangles | sent, `--no-occlusion` | sent, occlusion | of stream | pass 1 / pass 2 / occluded chunks "
      "| bytes saved by occlusion | AGP 8x ms off → on (bound) | PCIe x16 ms off → on (bound) | same fb_sha256 |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|")
for key, scene, view in VIEWS:
    on = {b: load(f"{key}_{b}_on.json") for b in ("agp8x", "pcie16")}
    off = {b: load(f"{key}_{b}_off.json") for b in ("agp8x", "pcie16")}
    if not on["agp8x"] or not off["agp8x"]:
        continue
    for f, label in ((0, "first"), (1, "next")):
        e = on["agp8x"]["per_frame"][f]
        o = e["occlusion"]
        o_off = off["agp8x"]
        stream = e["triangles_stream"]
        t = []
        for b in ("agp8x", "pcie16"):
            if on[b] and off[b]:
                eb = on[b]["per_frame"][f]
                t.append(f"{ms(off[b]['frame_seconds'])} → {ms(eb['frame_seconds'])} ({eb['bound_by']})")
            else:
                t.append("—")
        print(f"| {scene} | {view} | {label} | {stream:,} | {o_off['triangles_in']:,} | {e['triangles_in']:,} | "
              f"{100 * e['triangles_in'] / stream:.1f} % | {o['chunks_pass1']:,} / {o['chunks_pass2']:,} / {o['chunks_occluded']:,} | "
              f"{o['bytes_saved']:,} | {t[0]} | {t[1]} | {'yes' if e['fb_sha256'] == o_off['fb_sha256'] else 'NO'} |")
# the camera path
on = {b: load(f"path_{b}_on.json") for b in ("agp8x", "pcie16")}
off = {b: load(f"path_{b}_off.json") for b in ("agp8x", "pcie16")}
if on["agp8x"] and off["agp8x"]:
    a, z = on["agp8x"], off["agp8x"]
    n = len(a["per_frame"])
    same = sum(x["fb_sha256"] == y["fb_sha256"] for x, y in zip(a["per_frame"], z["per_frame"]))
    more = sum(x["triangles_in"] > y["triangles_in"] for x, y in zip(a["per_frame"], z["per_frame"]))
    print()
    print(f"knots and bunny along its path ({n} frames): {a['totals']['triangles_sent']:,} triangles sent with occlusion, "
          f"{z['totals']['triangles_sent']:,} without ({100 * a['totals']['triangles_sent'] / max(1, z['totals']['triangles_sent']):.1f} %); "
          f"{same} of {n} frames with the same fb_sha256; {more} frames sent more.")
    for b in ("agp8x", "pcie16"):
        if on[b] and off[b]:
            fa = [x["frame_seconds"] for x in on[b]["per_frame"]]
            fz = [x["frame_seconds"] for x in off[b]["per_frame"]]
            print(f"{b}: frame ms on {ms(min(fa))}–{ms(max(fa))} (mean {ms(sum(fa) / n)}), off {ms(min(fz))}–{ms(max(fz))} "
                  f"(mean {ms(sum(fz) / n)}); frames faster with occlusion: {sum(x < y for x, y in zip(fa, fz))} of {n}")
