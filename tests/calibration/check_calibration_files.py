#!/usr/bin/env python3
"""An independent reader of the files `encircle calibrate stereo` writes (PyYAML, not the
project's C++): left.yaml and right.yaml must have the shape ROS camera_calibration_parsers reads
(image_width, image_height, camera_name, camera_matrix 3x3, distortion_model,
distortion_coefficients 1xN, rectification_matrix 3x3, projection_matrix 3x4, each matrix
{rows, cols, data}), stereo.yaml a rotation 3x3 (orthonormal), a translation 3x1 and
baseline_m = |translation|, and the right projection's Tx = -fx' * baseline.
Usage: check_calibration_files.py DIR   (exit 0 when every rule holds; else the broken ones)"""
import math
import sys

import yaml

COUNTS = {"plumb_bob": 5, "rational_polynomial": 8, "equidistant": 4}


def matrix(doc, key, rows, cols, where, errors):
    m = doc.get(key)
    if not isinstance(m, dict) or set(m) != {"rows", "cols", "data"}:
        errors.append(f"{where}: {key} is not a map of rows, cols, data")
        return None
    if (rows is not None and m["rows"] != rows) or (cols is not None and m["cols"] != cols):
        errors.append(f"{where}: {key} is {m['rows']}x{m['cols']}, expected {rows}x{cols}")
        return None
    data = m["data"]
    if not isinstance(data, list) or len(data) != m["rows"] * m["cols"]:
        errors.append(f"{where}: {key}.data has {len(data)} values for {m['rows']}x{m['cols']}")
        return None
    if not all(isinstance(v, (int, float)) and math.isfinite(v) for v in data):
        errors.append(f"{where}: {key}.data has a value that is not a finite number")
        return None
    return data


def camera_info(path, errors):
    with open(path) as f:
        doc = yaml.safe_load(f)
    for key in ("image_width", "image_height"):
        if not isinstance(doc.get(key), int) or doc[key] <= 0:
            errors.append(f"{path}: {key} is not a positive integer")
    if not isinstance(doc.get("camera_name"), str):
        errors.append(f"{path}: camera_name is not a string")
    k = matrix(doc, "camera_matrix", 3, 3, path, errors)
    model = doc.get("distortion_model")
    if model not in COUNTS:
        errors.append(f"{path}: distortion_model {model!r} is not a ROS model")
    d = matrix(doc, "distortion_coefficients", 1, COUNTS.get(model), path, errors)
    r = matrix(doc, "rectification_matrix", 3, 3, path, errors)
    p = matrix(doc, "projection_matrix", 3, 4, path, errors)
    if k and not (k[0] > 0 and k[4] > 0 and k[8] == 1 and k[3] == k[6] == k[7] == 0):
        errors.append(f"{path}: camera_matrix is not [fx 0 cx; 0 fy cy; 0 0 1]")
    if r:
        for i in range(3):
            for j in range(3):
                dot = sum(r[3 * i + m] * r[3 * j + m] for m in range(3))
                if abs(dot - (1.0 if i == j else 0.0)) > 1e-6:
                    errors.append(f"{path}: rectification_matrix is not a rotation")
                    return doc
    if p and not (p[0] > 0 and p[5] > 0 and p[10] == 1 and p[8] == p[9] == p[11] == 0):
        errors.append(f"{path}: projection_matrix is not [fx' 0 cx' Tx; 0 fy' cy' Ty; 0 0 1 0]")
    return doc


def main(folder):
    errors = []
    left = camera_info(f"{folder}/left.yaml", errors)
    right = camera_info(f"{folder}/right.yaml", errors)
    with open(f"{folder}/stereo.yaml") as f:
        stereo = yaml.safe_load(f)
    rot = matrix(stereo, "rotation", 3, 3, "stereo.yaml", errors)
    t = matrix(stereo, "translation", 3, 1, "stereo.yaml", errors)
    if rot:
        det = (rot[0] * (rot[4] * rot[8] - rot[5] * rot[7]) - rot[1] * (rot[3] * rot[8] - rot[5] * rot[6])
               + rot[2] * (rot[3] * rot[7] - rot[4] * rot[6]))
        if abs(det - 1) > 1e-6:
            errors.append(f"stereo.yaml: rotation has det {det}")
    if t:
        norm = math.sqrt(sum(v * v for v in t))
        b = stereo.get("baseline_m")
        if not isinstance(b, float) or abs(b - norm) > 1e-9 * norm:
            errors.append(f"stereo.yaml: baseline_m {b} is not |translation| = {norm}")
        if not errors:
            pr = right["projection_matrix"]["data"]
            if abs(pr[3] + pr[0] * norm) > 1e-6 * pr[0] * norm:
                errors.append(f"right.yaml: projection Tx {pr[3]} is not -fx' * baseline = {-pr[0] * norm}")
            if left["projection_matrix"]["data"][3] != 0:
                errors.append("left.yaml: projection Tx is not 0")
    for e in errors:
        print(e)
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
