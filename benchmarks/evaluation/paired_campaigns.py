#!/usr/bin/env python3
"""Compares two `ldvcal montecarlo` campaigns run on the same seeds, seed by seed.

    python3 benchmarks/evaluation/paired_campaigns.py A/runs.csv B/runs.csv [--method smoother]

Two campaigns on the same seeds share every random stream that their scenarios share (the IMU and
LDV errors of the stress variants, for one), so their errors are strongly correlated and their RMS
errors differ by much less than either's Monte Carlo spread. The paired difference of the squared
errors d_i = e_a,i^2 - e_b,i^2 has the standard error sd(d) / sqrt(n); z = mean(d) / that is the
evidence that one has the smaller mean squared error (|z| < 2: no evidence at 95 %). Prints, per
parameter: both RMS errors, their ratio a / b, the mean of d with its standard error and z, and
the correlation of the errors. Only the Python standard library.
"""

import argparse
import csv
import math
import sys


def read_errors(path, method):
    """{(seed, parameter): error} of one campaign's runs.csv (comment lines start with '#')."""
    with open(path, newline="") as f:
        rows = csv.DictReader(line for line in f if not line.startswith("#"))
        return {(int(r["seed"]), r["parameter"]): float(r["error"]) for r in rows if r["method"] == method}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("a", help="runs.csv of the first campaign")
    parser.add_argument("b", help="runs.csv of the second campaign")
    parser.add_argument("--method", default="smoother", help="method to compare (default smoother)")
    args = parser.parse_args()
    a, b = read_errors(args.a, args.method), read_errors(args.b, args.method)
    parameters = sorted({p for (_, p) in a} & {p for (_, p) in b})
    if not parameters:
        sys.exit(f"paired_campaigns: no common parameter of method {args.method} in {args.a} and {args.b}")
    print("parameter,seeds,rms_a,rms_b,ratio_a_over_b,mean_diff_sq,se_diff_sq,z,error_correlation")
    for p in parameters:
        seeds = sorted(s for (s, q) in a if q == p and (s, p) in b)
        n = len(seeds)
        if n < 3:
            continue
        ea = [a[(s, p)] for s in seeds]
        eb = [b[(s, p)] for s in seeds]
        rms_a = math.sqrt(sum(x * x for x in ea) / n)
        rms_b = math.sqrt(sum(y * y for y in eb) / n)
        d = [x * x - y * y for x, y in zip(ea, eb)]
        mean_d = sum(d) / n
        se_d = math.sqrt(sum((x - mean_d) ** 2 for x in d) / (n - 1) / n)
        ma, mb = sum(ea) / n, sum(eb) / n
        cov = sum((x - ma) * (y - mb) for x, y in zip(ea, eb)) / (n - 1)
        va = sum((x - ma) ** 2 for x in ea) / (n - 1)
        vb = sum((y - mb) ** 2 for y in eb) / (n - 1)
        corr = cov / math.sqrt(va * vb) if va > 0 and vb > 0 else float("nan")
        z = mean_d / se_d if se_d > 0 else float("nan")
        ratio = rms_a / rms_b if rms_b > 0 else float("nan")
        print(f"{p},{n},{rms_a:.6g},{rms_b:.6g},{ratio:.4f},{mean_d:.4g},{se_d:.4g},{z:.2f},{corr:.4f}")


if __name__ == "__main__":
    main()
