#!/usr/bin/env python3
"""Compare the pruned `atlas query --shape ID` results of scripts/query_tosca.sh with the brute-force
ranking from the stored distance matrix, and summarise the geodesics skipped and the times.

Usage: python3 scripts/query_compare.py OUT_DIR K
Reads OUT_DIR/matrix.json (atlas distances --json), OUT_DIR/kK/*.json (atlas query --json),
OUT_DIR/brute/*.json (atlas query --brute-force --json); writes OUT_DIR/summary_kK.json.

The skip fractions for other K are replayed: the pruning rule of stats/retrieval.h (first K
geodesics in bound order, then rounds of `batch`, stop when the next bound exceeds the K-th
distance) applied to the measured bounds and the stored distances. It is deterministic, so the
replay is what `atlas query --k K` computes; the K of the runs themselves is checked against it.
"""
import glob
import json
import os
import statistics
import sys


def ranking(cands, dist, k):
    order = sorted(range(len(cands)), key=lambda i: (dist[i], i))
    return order[:k]


def replay(bounds, dist, k, batch):
    n = len(bounds)
    k = min(k, n)
    order = sorted(range(n), key=lambda i: (bounds[i], i))
    done, nxt = [], 0
    while nxt < n:
        want = k - len(done) if len(done) < k else batch
        dk = sorted((dist[i], i) for i in done)[k - 1][0] if len(done) >= k else float("inf")
        rnd = []
        while len(rnd) < want and nxt < n and not bounds[order[nxt]] > dk:
            rnd.append(order[nxt])
            nxt += 1
        if not rnd:
            break
        done += rnd
    return len(done)


def main():
    out, k = sys.argv[1], int(sys.argv[2])
    m = json.load(open(os.path.join(out, "matrix.json")))
    ids, M = m["ids"], m["matrix"]
    at = {s: i for i, s in enumerate(ids)}
    files = sorted(glob.glob(os.path.join(out, "k%d" % k, "*.json")))
    equal, total_c, total_s, mismatches, bound_viol, norm_viol = 0, 0, 0, [], 0, 0
    secs, reg_secs, geo_secs, tight, per_query = [], [], [], [], []
    replays = {kk: [0, 0] for kk in (1, 2, 3, 5, 10)}
    norm_skippable, ncand = 0, 0
    rows = []  # (bounds, distances, batch) per query, for the hindsight replay
    for f in files:
        q = json.load(open(f))
        qi = at[q["query"]]
        cands = [c["id"] for c in q["candidates"]]
        dist = [M[qi][at[c]] for c in cands]
        bounds = [c["lower_bound"] for c in q["candidates"]]
        top = ranking(cands, dist, k)
        got = [at_c for at_c in (cands.index(n["id"]) for n in q["nearest"])]
        same = got == top and all(q["nearest"][j]["distance"] == dist[top[j]] for j in range(len(top)))
        for j, c in enumerate(q["candidates"]):
            if c["computed"] and c["distance"] != dist[j]:
                same = False
            if not bounds[j] <= dist[j]:
                bound_viol += 1
            if c["norm_gap"] > dist[j]:
                norm_viol += 1
            tight.append(bounds[j] / dist[j] if dist[j] > 0 else 1.0)
        dk = dist[top[-1]]
        norm_skippable += sum(1 for c in q["candidates"] if c["norm_gap"] > dk)
        ncand += len(cands)
        equal += same
        if not same:
            mismatches.append(q["query"])
        total_c += q["geodesics_computed"]
        total_s += q["geodesics_skipped"]
        if replay(bounds, dist, k, q["batch"]) != q["geodesics_computed"]:
            mismatches.append(q["query"] + " (replay differs)")
        for kk in replays:
            replays[kk][0] += replay(bounds, dist, kk, q["batch"])
            replays[kk][1] += len(cands)
        rows.append((bounds, dist, q["batch"]))
        secs.append(q["seconds"])
        reg_secs.append(q["registration_seconds"])
        geo_secs.append(q["geodesic_seconds"])
        per_query.append({"query": q["query"], "computed": q["geodesics_computed"], "skipped": q["geodesics_skipped"],
                          "seconds": q["seconds"], "nearest": [n["id"] for n in q["nearest"]]})
    # hindsight, NOT a proven bound: the bounds scaled by the largest bound / distance seen here
    r_max = max(tight)
    hind = [0, 0]
    for b, d, batch in rows:
        hind[0] += replay([x / r_max for x in b], d, k, batch)
        hind[1] += len(b)
    brute = []
    for f in sorted(glob.glob(os.path.join(out, "brute", "*.json"))):
        b = json.load(open(f))
        pf = os.path.join(out, "k%d" % k, os.path.basename(f))
        p = json.load(open(pf)) if os.path.exists(pf) else None
        # thread time (less sensitive to the load than wall time): what the skipped geodesics cost
        skipped = {c["id"] for c in p["candidates"] if not c["computed"]} if p else set()
        work = sum(c["registration_seconds"] + c["geodesic_seconds"] for c in b["candidates"])
        saved = sum(c["geodesic_seconds"] for c in b["candidates"] if c["id"] in skipped)
        brute.append({"query": b["query"], "seconds": b["seconds"], "registration_seconds": b["registration_seconds"],
                      "thread_seconds": work, "thread_seconds_saved_by_pruning": saved,
                      "geodesic_seconds": b["geodesic_seconds"], "pruned_seconds": p["seconds"] if p else None,
                      "same_nearest": p is not None and p["nearest"] == b["nearest"]})
    s = {
        "k": k, "queries": len(files), "identical_to_brute_force": equal, "mismatches": mismatches,
        "bound_violations": bound_viol, "geodesics_computed": total_c, "geodesics_skipped": total_s,
        "skipped_fraction": total_s / max(1, total_c + total_s),
        "seconds_per_query": {"mean": statistics.mean(secs), "min": min(secs), "max": max(secs)},
        "registration_seconds_per_query": statistics.mean(reg_secs),
        "geodesic_seconds_per_query": statistics.mean(geo_secs),
        "bound_over_distance": {"mean": statistics.mean(tight), "min": min(tight), "max": max(tight)},
        "replayed_skipped_fraction": {str(kk): 1 - v[0] / v[1] for kk, v in replays.items()},
        "hindsight_scaled_bound": {"scale": 1 / r_max, "skipped_fraction": 1 - hind[0] / hind[1]},
        "norm_gap": {"above_distance": norm_viol, "pairs": ncand,
                     "above_kth_distance (registrations it could skip, if it were proven)": norm_skippable},
        "brute_force_runs": brute, "per_query": per_query,
    }
    json.dump(s, open(os.path.join(out, "summary_k%d.json" % k), "w"), indent=1)
    print("K = %d: %d of %d queries identical to the brute-force ranking (mismatches: %s); bound above distance: %d pairs"
          % (k, equal, len(files), mismatches or "none", bound_viol))
    print("geodesics: %d computed, %d skipped (%.1f%%)" % (total_c, total_s, 100 * s["skipped_fraction"]))
    print("per query: %.1f s on average (%.1f-%.1f; registrations %.1f s, geodesics %.1f s)"
          % (s["seconds_per_query"]["mean"], min(secs), max(secs), s["registration_seconds_per_query"],
             s["geodesic_seconds_per_query"]))
    print("bound / distance: mean %.3f, min %.3f, max %.3f" % (statistics.mean(tight), min(tight), max(tight)))
    print("replayed skipped fraction: " + ", ".join("K=%s %.1f%%" % (kk, 100 * v) for kk, v in s["replayed_skipped_fraction"].items()))
    print("hindsight (not proven): bounds / %.3f would skip %.1f%%" % (r_max, 100 * (1 - hind[0] / hind[1])))
    print("norm gap: above the distance for %d of %d pairs; above the K-th distance for %d" % (norm_viol, ncand, norm_skippable))
    for b in brute:
        print("brute force %s: %.1f s (registrations %.1f, geodesics %.1f) against %s s pruned; same nearest: %s; "
              "the skipped geodesics took %.0f%% of its thread time"
              % (b["query"], b["seconds"], b["registration_seconds"], b["geodesic_seconds"], b["pruned_seconds"], b["same_nearest"],
                 100 * b["thread_seconds_saved_by_pruning"] / b["thread_seconds"]))


if __name__ == "__main__":
    main()
