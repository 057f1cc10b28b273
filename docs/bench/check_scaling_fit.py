#!/usr/bin/env python3
# python3 docs/bench/check_scaling_fit.py out/scaling/scaling.csv (a minute or two)
# Independent check of examples/scaling.rs's fits from its CSV: the log-log
# line by statistics.linear_regression, the growth t0 + c x^b by a fine
# scan of b and t0 with c in closed form (a different parametrisation).
import csv, math, statistics, sys
rows = list(csv.DictReader(open(sys.argv[1])))
for param in dict.fromkeys(r["parameter"] for r in rows):
    pts = [r for r in rows if r["parameter"] == param]
    for fig in ["median_us", "learning_median_us", "mean_us"]:
        xt = [(float(r["value"]), float(r[fig])) for r in pts]
        lo, hi = xt[0][0], xt[-1][0]
        up = [p for p in xt if p[0] >= math.sqrt(lo * hi)]
        lr = statistics.linear_regression([math.log(x) for x, _ in up], [math.log(t) for _, t in up])
        a, c = lr.slope, math.exp(lr.intercept)
        res = [t / (c * x ** a) - 1 for x, t in up]
        rms = math.sqrt(sum(r * r for r in res) / len(res))
        best = None
        if len(xt) >= 3:
            tmin = min(t for _, t in xt)
            for ib in range(5, 401):
                b = ib / 100
                for it in range(0, 1001):
                    t0 = tmin * it / 1000
                    # c minimising sum(((t0 + c x^b) - t)/t)^2 for this t0
                    num = sum((x ** b / t) * (1 - t0 / t) for x, t in xt)
                    den = sum((x ** b / t) ** 2 for x, t in xt)
                    cc = max(num / den, 0.0)
                    ss = sum(((t0 + cc * x ** b) / t - 1) ** 2 for x, t in xt)
                    if best is None or ss < best[0]:
                        best = (ss, t0, cc, b)
        g = "" if best is None else f"growth t0 {best[1]:.2f} b {best[3]:.2f} rms {100*math.sqrt(best[0]/len(xt)):.1f}%"
        print(f"{param:5} {fig:19} loglog alpha {a:.2f} rms {100*rms:.1f}%  {g}")
