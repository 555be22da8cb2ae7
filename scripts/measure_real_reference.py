#!/usr/bin/env python3
"""Independent reference measurements of the low-Weber rebound movies (GIF, side view).

Reads movie5.gif and movie7.gif, finds the recorded frames, the scale bar, the drops and the
substrate (mirror) line, tracks every drop and writes

    reference.csv  one row per drop (impact, rebound, D0, beta_max, ...)
    tracks.csv     one row per drop and recorded frame (centroid, bottom edge, width, contact)
    layout.png     column ranges, mirror lines and scale bars drawn on one frame per movie

The method is described in fixtures/real/low-weber-rebound/README.md. In short:
- frames are decoded with Pillow (composited, 8-bit grey: the colours used are grey to within 3
  levels). Each GIF opens with a held still (the first recorded frame repeated while the text
  labels fade out) and movie5 also ends with one: the recorded frames run from the last held
  frame to the last frame that changes;
- the backlight is saturated white above the substrate and two drops of movie5 hardly move, so a
  per-pixel max over frames would keep them as "background": the drops are segmented by a fixed
  grey level (dark < 128) instead;
- the scale bar is the largest filled dark rectangle; it and its caption are blanked. Components
  under 1500 px (letters) are not drops. The drops' column ranges are the runs of columns that
  drop components cover in any recorded frame;
- substrate line: mirror line between a drop's bottom edge and its reflection's top edge, each
  edge at its own half-contrast level, median over the frames with the smallest gaps;
- contact: the drop's dark component reaches 2 px below the mirror line (merged with its
  reflection, no bright gap left);
- the drop is its dark component above the mirror line with holes (the bright lensed centre)
  filled; centroid = mean of pixel centres (pixel centre origin, y down);
- speeds: quadratic fits (free acceleration) of the centre of mass (the silhouette taken as a
  body of revolution) over the free-flight frames on the frame grid, evaluated where the
  extrapolated bottom edge meets the mirror line. movie5's first and last recorded frames are
  off the grid; their times are measured from the flights next to them.
Needs numpy, Pillow and scipy (scipy comes with scikit-image).
Run: python3 scripts/measure_real_reference.py [DATA_DIR] [OUT_DIR]
"""
import csv
import math
import os
import sys

import numpy as np
from PIL import Image, ImageSequence
from scipy import ndimage

G_M_S2 = 9.81
DARK = 128  # grey level: below is drop (or scale bar, text, reflection)
MIN_DROP_AREA_PX = 1500  # letters are <= 150 px; the smallest drop's dark ring is ~2200 px
CONTACT_DEPTH_PX = 2  # the drop's component must reach this far below the mirror line
NEAR_GAP_PX = 16.0  # mirror estimates from gaps up to this size (the view is slightly tilted)
BAR_UNC_PX = 1.0  # the bar's length: each anti-aliased end is known to +-0.5 px
SURFACE_UNC_PX = 1.0  # mirror line vs the drop/reflection boundary seen by eye: within 0.8 px
OFF_GRID = 0.1  # an end frame whose time is off the frame grid by more than this (in frames)

# The captions' dimensionless numbers, per drop left to right: (We, Bo). Used only for the
# consistency checks printed at the end (We / Bo = V^2 / (g R) and Bo ratios = (R ratios)^2).
CAPTIONS = {
    "movie5": [(0.006, 0.02), (0.023, 0.02), (0.253, 0.02), (2.269, 0.02)],
    "movie7": [(0.13, 0.006), (0.17, 0.075)],
}

LAYOUT_FRAMES = {"movie5": 44, "movie7": 62}  # frames drawn in layout.png

MOVIES = {
    # caption: played at 3/1600 x real speed, 100 ms per GIF frame -> 0.1875 ms per frame
    "movie5": {"fps": 1600.0 / 3.0 / 0.1, "bar_m": 0.4e-3},
    # caption: played at 1/300 x real speed, 100 ms per GIF frame -> 1/3 ms per frame
    "movie7": {"fps": 300.0 / 0.1, "bar_m": 0.3e-3},
}


def load_gif(path):
    """All frames as a (n, h, w) uint8 grey array, plus the set of frame durations in ms."""
    im = Image.open(path)
    frames, durations = [], set()
    for frame in ImageSequence.Iterator(im):
        frames.append(np.asarray(frame.convert("L")))
        durations.add(frame.info.get("duration"))
    return np.stack(frames), sorted(durations)


def recorded_range(frames):
    """First and last GIF frame (0-based, inclusive) that are distinct recorded frames.

    A drop moving into new pixels darkens them; the fading labels only brighten. The film starts
    at the frame before the first one that darkens > 50 px by > 60 levels and ends at the last.
    """
    a = frames.astype(np.int16)
    moving = [g for g in range(1, len(a)) if int(((a[g] - a[g - 1]) < -60).sum()) > 50]
    return moving[0] - 1, moving[-1]


def scale_bar(frame):
    """The scale bar: the largest dark filled rectangle (fill > 0.95, width > 3 x height).

    Returns (length_px, (x_first, x_last, y_first, y_last)). The length is the integrated
    darkness (255 - I) / (255 - I_bar) of the bar's inner rows, so grey end columns count in part.
    """
    lab, _ = ndimage.label(frame < DARK)
    best = None
    for i, sl in enumerate(ndimage.find_objects(lab), start=1):
        h, w = sl[0].stop - sl[0].start, sl[1].stop - sl[1].start
        area = int((lab[sl] == i).sum())
        if w > 3 * h and area > 0.95 * w * h and (best is None or area > best[0]):
            best = (area, sl)
    sl = best[1]
    y0, y1, x0, x1 = sl[0].start, sl[0].stop - 1, sl[1].start, sl[1].stop - 1
    inner = frame[y0 + 1:y1, max(x0 - 3, 0):x1 + 4].astype(float)
    ink = float(np.median(frame[y0 + 1:y1, x0 + 1:x1]))
    lengths = ((255.0 - inner) / (255.0 - ink)).clip(0, 1).sum(axis=1)
    return float(np.median(lengths)), (x0, x1, y0, y1)


def blank_bar_and_caption(frames, box):
    """Whiten the bar and every dark component lying wholly in a box around it and its caption."""
    x0, x1, y0, y1 = box
    h = y1 - y0 + 1
    bx0, bx1, by0, by1 = max(x0 - 10, 0), x1 + 10, max(y0 - 3 * h - 25, 0), y1 + 5
    out = frames.copy()
    for g in range(len(frames)):
        lab, _ = ndimage.label(frames[g] < 250)
        for i, sl in enumerate(ndimage.find_objects(lab), start=1):
            if (sl[1].start >= bx0 and sl[1].stop - 1 <= bx1 and sl[0].start >= by0
                    and sl[0].stop - 1 <= by1):
                out[g][sl][lab[sl] == i] = 255
    return out


def drop_components(frame):
    """Slices of dark components that can be drops (or a drop merged with its reflection)."""
    lab, _ = ndimage.label(frame < DARK)
    out = []
    for i, sl in enumerate(ndimage.find_objects(lab), start=1):
        area = int((lab[sl] == i).sum())
        h, w = sl[0].stop - sl[0].start, sl[1].stop - sl[1].start
        if area >= MIN_DROP_AREA_PX and area <= 0.95 * w * h:
            out.append(sl)
    return out


def column_ranges(frames, rec, pad=6):
    """Column runs covered by drop components in any recorded frame, widened by pad px."""
    w = frames.shape[2]
    cover = np.zeros(w, bool)
    for g in range(rec[0], rec[1] + 1):
        for sl in drop_components(frames[g]):
            cover[sl[1]] = True
    runs, x = [], 0
    while x < w:
        if cover[x]:
            start = x
            while x < w and cover[x]:
                x += 1
            lo, hi = max(start - pad, 0), min(x - 1 + pad, w - 1)
            if runs and lo <= runs[-1][1] + 1:
                runs[-1] = (runs[-1][0], hi)
            else:
                runs.append((lo, hi))
        else:
            x += 1
    return runs


def crossing(profile, y_from, level, step):
    """Sub-pixel position where profile crosses level, searching from y_from in direction step."""
    y = y_from
    while 0 <= y + step < len(profile):
        a, b = float(profile[y]), float(profile[y + step])
        if (a - level) * (b - level) <= 0 and a != b:
            return y + step * (a - level) / (a - b)
        y += step
    return None


def mirror_estimate(roi):
    """(mirror line, drop bottom edge, reflection top edge) in a drop's ROI, or None.

    The upper large dark component is the drop, the next one below it the reflection; the edges
    are read in the column through the drop's lowest dark pixel, each at the level halfway between
    the bright gap and its own dark level.
    """
    lab, n = ndimage.label(roi < DARK)
    if n < 2:
        return None
    objs = ndimage.find_objects(lab)
    sizes = ndimage.sum(np.ones_like(lab), lab, index=range(1, n + 1))
    big = sorted((i + 1 for i in range(n) if sizes[i] >= 300), key=lambda i: objs[i - 1][0].start)
    if len(big) < 2:
        return None
    drop, refl = big[0], big[1]
    yr = objs[refl - 1][0].start
    if yr <= objs[drop - 1][0].stop:
        return None
    ys, xs = np.nonzero(lab == drop)
    yb = int(ys.max())
    x = int(round(xs[ys == yb].mean()))
    prof = roi[:, x].astype(float)
    if yr >= len(prof) or lab[yr:, x].max() != refl:
        return None
    gap = prof[yb + 1:yr + 1]
    bright = float(gap.max())
    if bright < 200:  # no clear gap in this column
        return None
    ink = float(np.median(prof[max(yb - 4, 0):yb + 1]))
    y_drop = crossing(prof, yb, 0.5 * (bright + ink), +1)
    y_gap = int(np.argmax(gap)) + yb + 1
    refl_level = float(prof[yr:yr + 6].min())
    y_refl = crossing(prof, y_gap, 0.5 * (bright + refl_level), +1)
    if y_drop is None or y_refl is None or y_refl - y_drop < 1.0:
        return None
    return 0.5 * (y_drop + y_refl), y_drop, y_refl


def drop_mask(roi, y_surface):
    """The drop above the mirror line, holes filled, and whether it touches its reflection.

    The bright lensed centre can open onto the cut line while the drop sits on the surface, so
    the cut row is closed before the holes are filled.
    """
    lab, n = ndimage.label(roi < DARK)
    if n == 0:
        return None, False
    cut = int(math.floor(y_surface)) + 1  # rows < cut lie above the line
    above = ndimage.sum(np.ones(cut * roi.shape[1]), lab[:cut].ravel(), index=range(1, n + 1))
    best = 1 + int(np.argmax(above))
    if above[best - 1] < MIN_DROP_AREA_PX // 2:
        return None, False
    comp = lab == best
    in_contact = bool(comp[cut + CONTACT_DEPTH_PX - 1:].any())
    m = comp[:cut]
    closed = np.vstack([m, np.zeros((1, m.shape[1]), bool)])
    last = np.nonzero(m[-1])[0]
    if len(last):
        closed[-1, last.min():last.max() + 1] = True
    filled = ndimage.binary_fill_holes(closed)[:-1]
    lab2, n2 = ndimage.label(filled)
    if n2 > 1:
        sizes = ndimage.sum(np.ones_like(lab2), lab2, index=range(1, n2 + 1))
        filled = lab2 == 1 + int(np.argmax(sizes))
    return filled, in_contact


def shape_stats(mask, roi, x_offset, frame_width):
    """Centroid, bottom edge (sub-pixel), extents and volume-equivalent diameter of a drop mask."""
    ys, xs = np.nonzero(mask)
    widths = mask.sum(axis=1).astype(float)
    rows = np.arange(mask.shape[0])
    vol = float((math.pi / 4.0 * widths ** 2).sum())  # a body of revolution about a vertical axis
    yb = int(ys.max())
    x = int(round(xs[ys == yb].mean()))
    y_bottom = crossing(roi[:, x].astype(float), yb, DARK, +1)
    if y_bottom is None or y_bottom > yb + 1:
        y_bottom = yb + 0.5  # cut at the mirror line: the pixel's lower edge
    left, right = int(xs.min()) + x_offset, int(xs.max()) + x_offset
    return {
        "area_px": len(ys),
        "cx_px": float(xs.mean()) + x_offset,
        "cy_px": float(ys.mean()),
        "cy_axisym_px": float((rows * widths ** 2).sum() / (widths ** 2).sum()),
        "bottom_px": float(y_bottom),
        "top_px": int(ys.min()),
        "left_px": left,
        "right_px": right,
        "width_px": right - left + 1,
        "height_px": int(yb - ys.min() + 1),
        "d_vol_px": (6.0 * vol / math.pi) ** (1.0 / 3.0),
        "touches_edge": bool(ys.min() == 0 or left == 0 or right == frame_width - 1),
    }


def quad_fit(t, y):
    """y = c0 + c1 t + c2 t^2 by least squares: (coefficients, covariance, rms residual)."""
    t, y = np.asarray(t, float), np.asarray(y, float)
    A = np.vstack([np.ones_like(t), t, t * t]).T
    coef = np.linalg.lstsq(A, y, rcond=None)[0]
    r = y - A @ coef
    s2 = float((r ** 2).sum()) / max(len(t) - 3, 1)
    return coef, s2 * np.linalg.inv(A.T @ A), math.sqrt(s2)


def fixed_g_fit(t, y, g_px):
    """y = c0 + c1 t + g t^2 / 2 with g fixed: (c0, c1, sigma_c1, rms residual)."""
    t, y = np.asarray(t, float), np.asarray(y, float)
    z = y - 0.5 * g_px * t * t
    A = np.vstack([np.ones_like(t), t]).T
    coef = np.linalg.lstsq(A, z, rcond=None)[0]
    r = z - A @ coef
    s2 = float((r ** 2).sum()) / max(len(t) - 2, 1)
    return coef[0], coef[1], math.sqrt(s2 * np.linalg.inv(A.T @ A)[1, 1]), math.sqrt(s2)


def root_near(c0, c1, c2, target, near):
    """Root of c0 + c1 t + c2 t^2 = target nearest to near (None if there is none)."""
    if abs(c2) < 1e-12:
        return (target - c0) / c1 if c1 else None
    disc = c1 * c1 - 4 * c2 * (c0 - target)
    if disc < 0:
        return None
    roots = [(-c1 - math.sqrt(disc)) / (2 * c2), (-c1 + math.sqrt(disc)) / (2 * c2)]
    return min(roots, key=lambda r: abs(r - near))


def end_frame_times(tracks, rec):
    """Times (in frame intervals from the first recorded frame) of the two end frames.

    The held end stills need not lie on the frame grid: each drop's free flight over the six
    frames next to an end frame is fitted and solved for the time at which it had the end frame's
    centroid; drops moving < 1 px per frame there are too slow to tell.
    """
    out = {}
    for end, inner, guess in ((rec[0], range(rec[0] + 1, rec[0] + 7), 0.0),
                              (rec[1], range(rec[1] - 6, rec[1]), float(rec[1] - rec[0]))):
        est = []
        for by_frame in tracks:
            frames = [g for g in inner if g in by_frame and not by_frame[g]["contact"]]
            if end not in by_frame or len(frames) < 6 or by_frame[end]["contact"]:
                continue
            t = [g - rec[0] for g in frames]
            coef, _, _ = quad_fit(t, [by_frame[g]["cy_px"] for g in frames])
            if abs(coef[1] + 2 * coef[2] * guess) < 1.0:
                continue
            r = root_near(coef[0], coef[1], coef[2], by_frame[end]["cy_px"], guess)
            if r is not None:
                est.append(r)
        out[end] = (float(np.median(est)) if est else guess, est)
    return out


def analyse_movie(name, path, cfg):
    frames, durations = load_gif(path)
    n_frames, height, width = frames.shape
    rec = recorded_range(frames)
    fps = cfg["fps"]
    bar_px, bar_box = scale_bar(frames[rec[0]])
    frames = blank_bar_and_caption(frames, bar_box)
    um_per_px = cfg["bar_m"] * 1e6 / bar_px
    m_per_px = um_per_px * 1e-6
    scale_rel_unc = BAR_UNC_PX / bar_px
    ranges = column_ranges(frames, rec)
    info = {
        "movie": name, "frames": n_frames, "width": width, "height": height, "rec": rec,
        "durations_ms": durations, "bar_px": bar_px, "bar_box": bar_box, "um_per_px": um_per_px,
        "m_per_px": m_per_px, "scale_rel_unc": scale_rel_unc, "fps": fps, "ranges": ranges,
        "g_px": G_M_S2 / m_per_px / fps ** 2,  # px per frame^2
    }
    drops = []
    for k, (x0, x1) in enumerate(ranges, start=1):
        roi = frames[:, :, x0:x1 + 1]
        mirrors = [(g,) + e for g in range(rec[0], rec[1] + 1)
                   if (e := mirror_estimate(roi[g])) is not None]
        near = [m for m in mirrors if m[3] - m[2] <= NEAR_GAP_PX] or mirrors
        y_s = float(np.median([m[1] for m in near]))
        by_frame = {}
        for g in range(rec[0], rec[1] + 1):
            mask, contact = drop_mask(roi[g], y_s)
            if mask is not None:
                st = shape_stats(mask, roi[g], x0, width)
                st.update(frame=g, contact=contact)
                by_frame[g] = st
        drops.append({"drop": k, "x0": x0, "x1": x1, "y_s": y_s, "mirrors": mirrors,
                      "near": near, "by_frame": by_frame})
    times = end_frame_times([d["by_frame"] for d in drops], rec)
    t_of = {g: float(g - rec[0]) for g in range(rec[0], rec[1] + 1)}
    off_grid = set()
    for end, (t, _) in times.items():
        if abs(t - t_of[end]) > OFF_GRID:
            t_of[end] = t
            off_grid.add(end)
    info.update(end_times=times, off_grid=sorted(off_grid), t_of=t_of)
    rows = [summarise(name, d, info) for d in drops]
    return info, drops, rows


def summarise(name, d, info):
    rec, fps, m_per_px, t_of = info["rec"], info["fps"], info["m_per_px"], info["t_of"]
    by_frame, y_s = d["by_frame"], d["y_s"]
    near = [m[1] for m in d["near"]]
    row = {
        "movie": name, "drop": d["drop"], "x0_px": d["x0"], "x1_px": d["x1"],
        "bar_px": info["bar_px"], "scale_um_per_px": info["um_per_px"],
        "scale_unc_um_per_px": info["um_per_px"] * info["scale_rel_unc"], "fps": fps,
        "first_recorded_frame": rec[0], "last_recorded_frame": rec[1],
        "surface_y_px": y_s, "surface_frames": len(near),
        "surface_unc_px": max(SURFACE_UNC_PX, float(np.ptp(near)) / 2 if len(near) > 1 else 0.0),
        "surface_spread_px": float(np.ptp(near)) if len(near) > 1 else None,
        "reflection_from_y_px": int(math.floor(y_s)) + 1,
    }
    notes = []
    frames = sorted(by_frame)
    flight = lambda g: (g in by_frame and not by_frame[g]["contact"]
                        and not by_frame[g]["touches_edge"] and g not in info["off_grid"])
    contact = [g for g in frames if by_frame[g]["contact"]]
    if not contact:
        notes.append("no contact in the film")
        return finish(row, notes)
    impact = contact[0]
    row["impact_frame"] = impact
    if impact == rec[0]:
        notes.append("in contact in the first recorded frame")
    liftoff = next((g for g in range(impact + 1, rec[1] + 1)
                    if g in by_frame and not by_frame[g]["contact"]), None)
    row["liftoff_frame"] = liftoff
    second = None
    if liftoff is not None:
        second = next((g for g in range(liftoff + 1, rec[1] + 1)
                       if g in by_frame and by_frame[g]["contact"]), None)
    row["second_impact_frame"] = second

    # before contact: D0 and the impact speed
    pre_all = [g for g in range(rec[0], impact) if g in by_frame]
    pre = [g for g in pre_all if flight(g)]
    if pre_all:
        d0 = [by_frame[g]["d_vol_px"] for g in pre_all]
        row["d0_px"] = float(np.mean(d0))
        row["d0_std_px"] = float(np.std(d0))
        row["d0_m"] = row["d0_px"] * m_per_px
        # +-0.5 px at each edge, the frame-to-frame spread and the scale bar
        row["d0_unc_m"] = math.hypot(math.hypot(1.0, row["d0_std_px"]) * m_per_px,
                                     row["d0_m"] * info["scale_rel_unc"])
        row["d0_width_px"] = float(np.mean([by_frame[g]["width_px"] for g in pre_all]))
        row["d0_height_px"] = float(np.mean([by_frame[g]["height_px"] for g in pre_all]))
    if len(pre) >= 6:
        t = [t_of[g] for g in pre]
        speed = flight_speed(pre, t, by_frame, y_s, t[-1] + 0.5, info)
        near = pre[len(pre) // 2:]  # the half of the window next to the surface
        speed["window"] = flight_speed(near, [t_of[g] for g in near], by_frame, y_s,
                                       t[-1] + 0.5, info)["com"] - speed["com"]
        v = speed["com"]
        row.update(
            fit_pre_frames=f"{pre[0]}-{pre[-1]}", t_contact_frames=speed["t"] + rec[0],
            impact_speed_m_s=v, impact_speed_sigma_m_s=speed["sigma"],
            impact_speed_fixed_g_m_s=speed["fixed_g"], impact_speed_centroid_m_s=speed["area"],
            impact_speed_bottom_m_s=speed["bottom"], fit_pre_rms_px=speed["rms"],
            fit_pre_acc_m_s2=speed["acc"],
            impact_speed_unc_m_s=speed_uncertainty(speed, info))
        pre_speed = speed
    elif impact == rec[0]:
        notes.append("no free fall in the film: no impact speed or D0")
    else:
        notes.append(f"only {len(pre)} free-fall frames: no impact speed")

    # spreading during contact
    span = [g for g in frames if g >= impact and (liftoff is None or g < liftoff)]
    g_w = max(span, key=lambda g: by_frame[g]["width_px"])
    row["max_width_px"] = by_frame[g_w]["width_px"]
    row["max_width_frame"] = g_w
    if "d0_px" in row:
        row["beta_max"] = row["max_width_px"] / row["d0_px"]
        row["beta_max_unc"] = row["beta_max"] * math.hypot(1.0 / row["max_width_px"],
                                                           1.0 / row["d0_px"])
    if liftoff is None:
        notes.append("still in contact when the film ends: no lift-off, rise or restitution")
        return finish(row, notes)
    row["contact_time_s"] = (liftoff - impact) / fps
    row["contact_time_unc_s"] = 1.0 / fps  # each end is known to within one frame

    # flight after lift-off: up to the second contact or the film's end
    end = second - 1 if second is not None else rec[1]
    post = [g for g in range(liftoff, end + 1) if g in by_frame]
    coms = [by_frame[g]["cy_axisym_px"] for g in post]
    i_apex = int(np.argmin(coms))
    edge = any(by_frame[g]["touches_edge"] for g in post)
    # an apex counts when the flight goes on after it: a later grid frame lies lower by > 0.2 px
    later = [by_frame[g]["cy_axisym_px"] for g in post[i_apex + 1:] if g not in info["off_grid"]]
    apex = None
    if later and max(later) > coms[i_apex] + 0.2 and not edge:
        apex = post[i_apex]
        gaps = [y_s - by_frame[g]["bottom_px"] for g in post]
        cys = [by_frame[g]["cy_px"] for g in post]
        row.update(apex_frame=apex,
                   max_rise_com_m=(by_frame[impact]["cy_axisym_px"] - coms[i_apex]) * m_per_px,
                   max_rise_centroid_m=(by_frame[impact]["cy_px"] - min(cys)) * m_per_px,
                   max_rise_bottom_m=max(gaps) * m_per_px,
                   max_rise_bottom_frame=post[int(np.argmax(gaps))])
        rel = info["scale_rel_unc"]
        # centroids at impact and apex +-0.5 px (the cut at the line moves the first);
        # the bottom edge +-0.5 px and the line itself
        for key, px in (("max_rise_com", 0.5), ("max_rise_centroid", 0.5),
                        ("max_rise_bottom", math.hypot(0.5, SURFACE_UNC_PX))):
            row[key + "_unc_m"] = math.hypot(px * m_per_px, row[key + "_m"] * rel)
        up = [g for g in post if g <= apex and flight(g)]
    else:
        why = "the drop touches the frame edge" if edge else "the film ends before the apex"
        last = post[-1]
        notes.append(
            f"max rise not measurable: {why}; at the last frame {last} the centre of mass is "
            f"{(by_frame[impact]['cy_axisym_px'] - by_frame[last]['cy_axisym_px']) * m_per_px * 1e6:.0f}"
            f" um above its height at impact and the bottom "
            f"{(y_s - by_frame[last]['bottom_px']) * m_per_px * 1e6:.0f} um above the surface")
        up = [g for g in post if flight(g)]
    if len(up) >= 6:
        t = [t_of[g] for g in up]
        speed = flight_speed(up, t, by_frame, y_s, t[0] - 0.5, info)
        near = up[:(len(up) + 1) // 2]
        speed["window"] = flight_speed(near, [t_of[g] for g in near], by_frame, y_s,
                                       t[0] - 0.5, info)["com"] - speed["com"]
        row.update(
            fit_post_frames=f"{up[0]}-{up[-1]}", t_liftoff_frames=speed["t"] + rec[0],
            takeoff_speed_m_s=-speed["com"], takeoff_speed_sigma_m_s=speed["sigma"],
            takeoff_speed_centroid_m_s=-speed["area"], fit_post_rms_px=speed["rms"],
            fit_post_acc_m_s2=speed["acc"], takeoff_speed_unc_m_s=speed_uncertainty(speed, info))
        if row.get("impact_speed_m_s"):
            # scale and frame rate cancel in the ratio; a shift of the mirror line moves both
            # speeds the same way, so its share is taken from the ratio itself
            e = row["takeoff_speed_m_s"] / row["impact_speed_m_s"]
            e_shift = [speed[k] / pre_speed[k] for k in ("com_lower", "com_higher")]
            rel = math.hypot(speed_uncertainty(speed, info, False, False) / speed["com"],
                             speed_uncertainty(pre_speed, info, False, False) / pre_speed["com"])
            row.update(restitution=e,
                       restitution_unc=math.hypot(e * rel, 0.5 * (e_shift[0] - e_shift[1])),
                       restitution_centroid=row["takeoff_speed_centroid_m_s"]
                       / row["impact_speed_centroid_m_s"])
            row["contact_time_fit_s"] = (row["t_liftoff_frames"] - row["t_contact_frames"]) / fps
        if apex is None:
            # where a ballistic flight with the fitted take-off would peak (not a measurement)
            vup_px = row["takeoff_speed_m_s"] / (m_per_px * fps)
            acc_px = row["fit_post_acc_m_s2"] / (m_per_px * fps ** 2)
            notes.append(f"extrapolated, not measured: the fitted flight would carry the centre "
                         f"of mass {vup_px ** 2 / (2 * acc_px) * m_per_px * 1e6:.0f} um above its "
                         f"take-off height, {vup_px / acc_px:.1f} frames after take-off")
    else:
        notes.append(f"only {len(up)} flight frames after lift-off: no take-off speed")
    return finish(row, notes)


def flight_speed(frames, t, by_frame, y_s, t_near, info):
    """Vertical speed (m/s, down positive) where a free flight meets the surface.

    Quadratic fit (free acceleration) of the axisymmetric centre of mass over the frames,
    evaluated at the time the bottom edge, carried at its mean offset from the centre of mass,
    reaches the mirror line. Also the same with the area centroid, with the bottom edge itself
    and with the acceleration fixed at g, as cross-checks.
    """
    m_per_px, fps = info["m_per_px"], info["fps"]
    to_m_s = m_per_px * fps
    out = {}
    for key, col in (("com", "cy_axisym_px"), ("area", "cy_px")):
        y = [by_frame[g][col] for g in frames]
        coef, cov, rms = quad_fit(t, y)
        offset = float(np.mean([by_frame[g]["bottom_px"] - by_frame[g][col] for g in frames]))
        tc = root_near(*coef, y_s - offset, t_near)
        out[key] = (coef[1] + 2 * coef[2] * tc) * to_m_s
        if key == "com":
            grad = np.array([0.0, 1.0, 2.0 * tc])
            out.update(t=tc, sigma=math.sqrt(grad @ cov @ grad) * to_m_s, rms=rms,
                       acc=2 * coef[2] * m_per_px * fps ** 2)
            # the same with the mirror line moved down / up by its uncertainty
            for name, dy in (("com_lower", SURFACE_UNC_PX), ("com_higher", -SURFACE_UNC_PX)):
                ts = root_near(*coef, y_s + dy - offset, t_near)
                out[name] = (coef[1] + 2 * coef[2] * ts) * to_m_s
            c0, c1, _, _ = fixed_g_fit(t, y, info["g_px"])
            out["fixed_g"] = (c1 + info["g_px"] * tc) * to_m_s
    cb, _, _ = quad_fit(t, [by_frame[g]["bottom_px"] for g in frames])
    tb = root_near(*cb, y_s, t_near)
    out["bottom"] = (cb[1] + 2 * cb[2] * tb) * to_m_s
    return out


def speed_uncertainty(speed, info, with_scale=True, with_line=True):
    """Fit error, area centroid vs centre of mass, the fit window (all frames vs the half next
    to the surface: drag makes the acceleration vary), the evaluation time (the mirror line
    moved by its uncertainty) and the scale bar's share, added in quadrature.

    The fixed-g and bottom-edge fits are cross-checks, not error terms: the flight is not at g
    (air drag), and the bottom edge is blurred into the reflection near contact and moves with the
    shape oscillation after lift-off. The frame rate is an inference and is not included.
    """
    v = speed["com"]
    timing = 0.5 * abs(speed["com_lower"] - speed["com_higher"])
    terms = [speed["sigma"], speed["area"] - v, speed["window"]]
    if with_line:
        terms.append(timing)
    if with_scale:
        terms.append(v * info["scale_rel_unc"])
    return math.sqrt(sum(x * x for x in terms))


def finish(row, notes):
    row["notes"] = "; ".join(notes)
    return row


REF_COLUMNS = [
    ("movie", None), ("drop", None), ("x0_px", None), ("x1_px", None),
    ("bar_px", 2), ("scale_um_per_px", 4), ("scale_unc_um_per_px", 4), ("fps", 2),
    ("first_recorded_frame", None), ("last_recorded_frame", None),
    ("surface_y_px", 2), ("surface_unc_px", 2), ("reflection_from_y_px", None),
    ("impact_frame", None), ("fit_pre_frames", None), ("t_contact_frames", 2),
    ("impact_speed_m_s", 4), ("impact_speed_unc_m_s", 4), ("impact_speed_sigma_m_s", 5),
    ("impact_speed_centroid_m_s", 4), ("impact_speed_bottom_m_s", 4),
    ("impact_speed_fixed_g_m_s", 4), ("fit_pre_rms_px", 3), ("fit_pre_acc_m_s2", 2),
    ("d0_px", 2), ("d0_m", 8), ("d0_unc_m", 8),
    ("liftoff_frame", None), ("contact_time_s", 7), ("contact_time_unc_s", 7),
    ("contact_time_fit_s", 7),
    ("apex_frame", None), ("max_rise_com_m", 8), ("max_rise_com_unc_m", 8),
    ("max_rise_centroid_m", 8), ("max_rise_centroid_unc_m", 8),
    ("max_rise_bottom_m", 8), ("max_rise_bottom_unc_m", 8), ("max_rise_bottom_frame", None),
    ("fit_post_frames", None), ("t_liftoff_frames", 2),
    ("takeoff_speed_m_s", 4), ("takeoff_speed_unc_m_s", 4), ("takeoff_speed_sigma_m_s", 5),
    ("takeoff_speed_centroid_m_s", 4), ("fit_post_rms_px", 3), ("fit_post_acc_m_s2", 2),
    ("restitution", 3), ("restitution_unc", 3), ("restitution_centroid", 3),
    ("max_width_px", None), ("max_width_frame", None), ("beta_max", 3), ("beta_max_unc", 3),
    ("second_impact_frame", None), ("notes", None),
]

TRACK_COLUMNS = ["movie", "drop", "frame", "time_s", "contact", "area_px", "com_x_px", "com_y_px",
                 "com_y_axisym_px", "bottom_y_px", "gap_px", "left_px", "right_px", "top_px",
                 "width_px", "height_px", "d_vol_px"]


def fmt(v, digits):
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return ""
    return str(v) if digits is None else f"{v:.{digits}f}"


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    data = sys.argv[1] if len(sys.argv) > 1 else os.path.join(
        here, "..", "..", "shared", "data", "real", "low-weber-rebound")
    out = sys.argv[2] if len(sys.argv) > 2 else os.path.join(
        here, "..", "fixtures", "real", "low-weber-rebound")
    for name in MOVIES:
        if not os.path.isfile(os.path.join(data, name + ".gif")):
            sys.exit(f"{os.path.join(data, name + '.gif')}: not found (pass the data folder)")
    os.makedirs(out, exist_ok=True)
    rows, track_rows, layers = [], [], []
    for name, cfg in MOVIES.items():
        info, drops, movie_rows = analyse_movie(name, os.path.join(data, name + ".gif"), cfg)
        rows += movie_rows
        g = LAYOUT_FRAMES[name]
        frame = load_gif(os.path.join(data, name + ".gif"))[0][g]
        in_contact = [str(d["drop"]) for d in drops if d["by_frame"].get(g, {}).get("contact")]
        layers.append((frame, info, movie_rows,
                       f"{name} GIF frame {g} (in contact: drop {', '.join(in_contact)})"))
        print(f"{name}: {info['frames']} GIF frames {info['width']}x{info['height']}, durations "
              f"{info['durations_ms']} ms; recorded frames {info['rec'][0]}..{info['rec'][1]}; "
              f"scale bar {info['bar_px']:.2f} px at {info['bar_box']} -> "
              f"{info['um_per_px']:.4f} um/px; g = {info['g_px']:.4f} px/frame^2; "
              f"drop columns {info['ranges']}")
        for end, (t, est) in info["end_times"].items():
            print(f"  frame {end}: time {t:.3f} frame intervals after frame {info['rec'][0]} "
                  f"(per drop {[round(float(e), 3) for e in est]})"
                  + ("  OFF GRID" if end in info["off_grid"] else ""))
        for d in drops:
            print(f"  drop {d['drop']}: mirror line {d['y_s']:.2f} from {len(d['near'])} frames "
                  f"{[(m[0], round(m[1], 2)) for m in d['near']]}")
            for g, st in sorted(d["by_frame"].items()):
                track_rows.append([
                    name, d["drop"], g,
                    f"{info['t_of'][g] / info['fps']:.7f}", int(st["contact"]), st["area_px"],
                    f"{st['cx_px']:.2f}", f"{st['cy_px']:.2f}", f"{st['cy_axisym_px']:.2f}",
                    f"{st['bottom_px']:.2f}", f"{d['y_s'] - st['bottom_px']:.2f}",
                    st["left_px"], st["right_px"], st["top_px"], st["width_px"],
                    st["height_px"], f"{st['d_vol_px']:.2f}"])
    with open(os.path.join(out, "reference.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow([c for c, _ in REF_COLUMNS])
        for r in rows:
            w.writerow([fmt(r.get(c), d) for c, d in REF_COLUMNS])
    with open(os.path.join(out, "tracks.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(TRACK_COLUMNS)
        w.writerows(track_rows)
    write_layout(os.path.join(out, "layout.png"), layers)
    consistency_checks(rows)


def write_layout(path, layers):
    """A picture of the column ranges, mirror lines and scale bars on one contact frame each."""
    from PIL import ImageDraw
    images = []
    for frame, info, rows, label in layers:
        im = Image.fromarray((frame // 16 * 16 + 8).astype(np.uint8)).convert("RGB")
        d = ImageDraw.Draw(im)
        for r in rows:
            x0, x1, ys = r["x0_px"], r["x1_px"], r["surface_y_px"]
            d.rectangle([x0, 0, x1, frame.shape[0] - 1], outline=(0, 90, 255))
            d.line([(x0, round(ys)), (x1, round(ys))], fill=(255, 0, 0))
            d.text((x0 + 3, 2 if r["movie"] == "movie5" else 62), f"drop {r['drop']}  x {x0}..{x1}",
                   fill=(0, 90, 255))
            d.text((x0 + 3, round(ys) - 12), f"mirror y {ys:.1f}", fill=(255, 0, 0))
        bx0, bx1, by0, by1 = info["bar_box"]
        d.rectangle([bx0 - 2, by0 - 2, bx1 + 2, by1 + 2], outline=(255, 0, 0))
        d.text((bx0, by1 + 4), f"bar {info['bar_px']:.1f} px", fill=(255, 0, 0))
        d.text((4, frame.shape[0] - 12), label, fill=(255, 0, 0))
        images.append(im)
    sheet = Image.new("RGB", (max(i.width for i in images),
                              sum(i.height + 4 for i in images) - 4), (255, 255, 255))
    y = 0
    for im in images:
        sheet.paste(im, (0, y))
        y += im.height + 4
    sheet.quantize(colors=24, method=Image.Quantize.MEDIANCUT).save(path, optimize=True)


def consistency_checks(rows):
    """Checks that use no caption: free fall at g; and ones that use the captions' We and Bo."""
    print("consistency checks (R = D0 / 2):")
    by = {(r["movie"], r["drop"]): r for r in rows}
    for (movie, k), r in by.items():
        we, bo = CAPTIONS[movie][k - 1]
        line = f"  {movie} drop {k}: free-fall acceleration before / after contact "
        line += f"{r.get('fit_pre_acc_m_s2', float('nan')):.2f} / "
        line += f"{r.get('fit_post_acc_m_s2', float('nan')):.2f} m/s^2"
        if r.get("impact_speed_m_s") and r.get("d0_m"):
            v_cap = math.sqrt(we / bo * G_M_S2 * r["d0_m"] / 2)
            line += (f"; impact speed {r['impact_speed_m_s']:.4f} m/s vs sqrt(We/Bo g R) = "
                     f"{v_cap:.4f} m/s (ratio {r['impact_speed_m_s'] / v_cap:.3f})")
        print(line)
    d = {key: r["d0_m"] for key, r in by.items() if r.get("d0_m")}
    if ("movie7", 1) in d and ("movie7", 2) in d:
        print(f"  movie7 (D0 large / D0 small)^2 = {(d['movie7', 2] / d['movie7', 1]) ** 2:.3f}, "
              f"captions' Bo ratio {0.075 / 0.006:.3f} (scale-free)")
    d5 = [d[("movie5", k)] for k in (1, 2, 3) if ("movie5", k) in d]
    if d5 and ("movie7", 1) in d:
        ratio = (np.mean(d5) / d["movie7", 1]) ** 2
        print(f"  (D0 movie5 drops 1-3 / D0 movie7 small)^2 = {ratio:.3f}, captions' Bo ratio "
              f"{0.02 / 0.006:.3f} if the liquid is the same (tests the two scale bars)")


if __name__ == "__main__":
    main()
