"""The generality study for docs/results.md: every testbed under data/ (the MER-like one and the
ones tools/testbeds/make_testbeds.py designs), several forms of each physical effect and
perturbation sizes x0.5 to x2, five seeds each. Every number comes from `vgm simulate` and
`vgm evaluate` runs made here."""
import concurrent.futures
import json
import math
import os
import statistics
import subprocess

TESTBEDS = ["testbed", "long5", "offset6", "redundant7", "wide"]
ALGORITHMS = ["flight", "hips", "epec", "dhtune", "epec-interp", "joint"]
# Straightforward implementations (plain least squares, no priors, DHTune in the workspace) that
# vgm's HIPS and DHTune must never be worse than; EPEC is the paper's nearest vector already.
BASELINES = {"hips": "hips-plain", "dhtune": "dhtune-plain"}
SIZES = [10, 25, 50]
ONLINE_TARGETS = 10
ARM_SIDE = "joint_offsets,link_lengths,twists,base,quantization,detection"
CAMERA_SIDE = "camera,mount,quantization,detection"
# (label, --errors, --forms)
FORMS = [
    ("all, default forms", "all", "default"),
    ("all, payload droop + hysteresis", "all", "droop=payload,backlash=hysteresis"),
    ("all, bending + thermal + bar flex + detection bias", "all",
     "droop=bending,thermal,bar_flex,detection_bias"),
    ("all, sizes x0.5", "all", "scale=0.5"),
    ("all, sizes x2", "all", "scale=2"),
    ("arm-side (DH) errors only", ARM_SIDE, "default"),
    ("camera-side errors only", CAMERA_SIDE, "default"),
]


def run(args):
    return subprocess.run(args, check=True, capture_output=True, text=True).stdout


def mean(xs):
    return statistics.fmean(xs) if xs else float("nan")


def one(vgm, data_root, work, testbed, errors, forms, seed, online, auto):
    name = f"{testbed}_{errors.replace(',', '+')}_{forms.replace(',', '+').replace('=', '-')}_s{seed}"
    ds = os.path.join(work, name)
    if not os.path.exists(os.path.join(ds, "truth", "test_truth.csv")):
        run([vgm, "simulate", os.path.join(data_root, testbed), "--out", ds, "--seed", str(seed),
             "--errors", errors, "--forms", forms])
    path = os.path.join(ds, "generality.json")
    run([vgm, "evaluate", ds, "--algorithms", ",".join(ALGORITHMS + list(BASELINES.values())),
         "--sizes", ",".join(map(str, SIZES)), "--json", path])
    with open(path) as f:
        out = {"static": json.load(f)}
    if online:
        path = os.path.join(ds, "generality_online.json")
        run([vgm, "evaluate", ds, "--algorithms", "hips,epec,dhtune,epec-interp,joint", "--sizes",
             "50", "--online", "--targets", str(ONLINE_TARGETS), "--json", path])
        with open(path) as f:
            out["online"] = json.load(f)
    if auto:
        fit_dir = os.path.join(ds, "auto_model")
        run([vgm, "fit", ds, "--algorithm", "auto", "--out", fit_dir])
        with open(os.path.join(fit_dir, "fit.json")) as f:
            out["auto"] = json.load(f)["algorithm"]
    return out


def section(vgm, data_root, work, seeds, w):
    jobs = {}
    with concurrent.futures.ThreadPoolExecutor(max_workers=os.cpu_count() or 2) as pool:
        for t in TESTBEDS:
            for label, errors, forms in FORMS:
                for s in seeds:
                    default = label == FORMS[0][0]
                    jobs[(t, label, s)] = pool.submit(one, vgm, data_root, work, t, errors, forms,
                                                      s, default, default)
        r = {k: v.result() for k, v in jobs.items()}

    def score(t, label, alg, size, key="true_mean_mm"):
        return mean([r[(t, label, s)]["static"]["algorithms"][alg][str(size)][key] for s in seeds])

    def floor(t, label):
        return mean([r[(t, label, s)]["static"]["oracle"]["true_mean_mm"] for s in seeds])

    w("## Generality: other arms, other cameras, other error forms\n")
    w("Made by `tools/results/generality.py` (part of `bash deploy/results.sh`). Testbeds: "
      "`data/testbed` (MER-like: 5-DOF IDD, 640 x 480 CAHVORE, f 602 px, 10 cm baseline), and "
      "those `tools/testbeds/make_testbeds.py` designs: `long5` (a longer 5-DOF arm, 1024 x 1024 "
      "CAHVORE, f 1200 px, 20 cm baseline, 40° down), `offset6` (6-DOF with a shoulder offset, an "
      "elbow offset and a tool point off the last axis; CAHVOR, toed in), `redundant7` (7-DOF, "
      "1280 x 960, 25 cm baseline) and `wide` (CAHVORE linearity 0 with a moving entrance pupil, "
      "f 260 px). Each row is a simulated truth drawn with `vgm simulate --errors E --forms F`; "
      f"true metric, 50 training points, mean over seeds {', '.join(map(str, seeds))}; in "
      "brackets, the ratio to the floor (the oracle with the true models).\n")
    for t in TESTBEDS:
        w(f"### {t}\n")
        w("| truth | floor (mm) | " + " | ".join(ALGORITHMS) + " | auto's choices |")
        w("|---|---|" + "---|" * len(ALGORITHMS) + "---|")
        for label, _, _ in FORMS:
            fl = floor(t, label)
            cells = [f"{score(t, label, a, 50):.3f} ({score(t, label, a, 50) / fl:.2f})"
                     for a in ALGORITHMS]
            choices = [r[(t, label, s)].get("auto") for s in seeds]
            text = ", ".join(f"{c} ×{choices.count(c)}" for c in sorted(set(choices) - {None}))
            w(f"| {label} | {fl:.3f} | " + " | ".join(cells) + f" | {text} |")
        w("")

    # ---- the requirements, checked over every testbed and form --------------------------------
    w("### Checks over every testbed and form\n")
    worse = []
    for t in TESTBEDS:
        for label, _, _ in FORMS:
            for a in ALGORITHMS[1:]:
                for n0, n1 in zip(SIZES, SIZES[1:]):
                    rows = [r[(t, label, s)]["static"]["algorithms"][a] for s in seeds]
                    m0 = mean([x[str(n0)]["true_mean_mm"] for x in rows])
                    m1 = mean([x[str(n1)]["true_mean_mm"] for x in rows])
                    # the standard error of the mean over seeds x 49 targets
                    sd = mean([x[str(n1)]["true_std_mm"] for x in rows])
                    se = sd / math.sqrt(len(seeds) * rows[0][str(n1)]["targets"])
                    if m1 > m0 + se:
                        worse.append(f"{t} / {label} / {a}: {m0:.3f} mm at n={n0}, {m1:.3f} at n={n1}")
    w(f"- **More data never hurts**: {len(worse)} of "
      f"{len(TESTBEDS) * len(FORMS) * (len(ALGORITHMS) - 1) * (len(SIZES) - 1)} steps "
      "(10 → 25 → 50 training points, per testbed, form and algorithm) get worse by more than "
      "one standard error" + (":" if worse else "."))
    for x in worse:
        w(f"  - {x}")
    rep = []
    for t in TESTBEDS:
        rep.append((t, "dhtune", ARM_SIDE, score(t, FORMS[5][0], "dhtune", 50) / floor(t, FORMS[5][0])))
        rep.append((t, "hips", CAMERA_SIDE, score(t, FORMS[6][0], "hips", 50) / floor(t, FORMS[6][0])))
    w("- **On the errors each can represent** (DHTune: arm-side DH errors alone; HIPS: "
      "camera-side alone), ratio to the floor (target ≤ 2): " +
      ", ".join(f"{t} {a} {x:.2f}" for t, a, _, x in rep) + ".")
    joint_all = [(t, label, score(t, label, "joint", 50) / floor(t, label))
                 for t in TESTBEDS for label, e, _ in FORMS if e == "all"]
    w("- **joint** with every error on, ratio to the floor (moonshot target ≤ 1.25): worst "
      f"{max(x for _, _, x in joint_all):.2f} ({max(joint_all, key=lambda z: z[2])[0]}, "
      f"{max(joint_all, key=lambda z: z[2])[1]}), median "
      f"{statistics.median(x for _, _, x in joint_all):.2f}.")
    matches, total = 0, 0
    for t in TESTBEDS:
        for s in seeds:
            x = r[(t, FORMS[0][0], s)]
            st = x["static"]["algorithms"]
            best = min(ALGORITHMS, key=lambda a: st[a]["50"]["true_mean_mm"])
            b = st[best]["50"]
            se = b["true_std_mm"] / math.sqrt(b["targets"])
            matches += st[x["auto"]]["50"]["true_mean_mm"] <= b["true_mean_mm"] + se
            total += 1
    w(f"- **auto** (default forms) chose an algorithm within one standard error of the test "
      f"set's best (true metric) in {matches} of {total} data sets.")

    # ---- against straightforward implementations -------------------------------------------
    short = ["all", "payload + hysteresis", "bending + thermal + flex + bias", "x0.5", "x2",
             "arm-side", "camera-side"]
    w("\n### Against straightforward implementations\n")
    w("`hips-plain` and `dhtune-plain` (`vgm evaluate --algorithms hips-plain,dhtune-plain`) are "
      "HIPS and DHTune as the paper describes them, written plainly: unweighted least squares "
      "from the nominal models with no priors, no robust loss and no residual scale; HIPS refits "
      "every parameter of each camera model in pixels, DHTune every joint's a, alpha, d and "
      "offset and the tool point against the nominal cameras' triangulated fiducial (m). Each "
      "cell is vgm's true miss over the straightforward one's (50 training points, mean of the "
      "seeds): HIPS · DHTune; below 1, vgm's is better.\n")
    w("| testbed | " + " | ".join(short) + " |")
    w("|---|" + "---|" * len(FORMS))
    behind = []
    for t in TESTBEDS:
        cells = []
        for label, _, _ in FORMS:
            parts = []
            for a, plain in BASELINES.items():
                ours, theirs = score(t, label, a, 50), score(t, label, plain, 50)
                parts.append(f"{ours / theirs:.2f}")
                rows = [r[(t, label, s)]["static"]["algorithms"][a]["50"] for s in seeds]
                se = mean([x["true_std_mm"] for x in rows]) / math.sqrt(
                    len(seeds) * rows[0]["targets"])
                if ours > theirs + se:
                    behind.append(f"{t} / {label} / {a}: {ours:.3f} mm against {theirs:.3f}")
            cells.append(" · ".join(parts))
        w(f"| {t} | " + " | ".join(cells) + " |")
    w(f"\n**Never worse than a straightforward implementation**: {len(behind)} of "
      f"{len(TESTBEDS) * len(FORMS) * len(BASELINES)} comparisons worse by more than one "
      "standard error" + (":" if behind else "."))
    for x in behind:
        w(f"- {x}")

    # ---- predicted residuals --------------------------------------------------------------------
    w("\n### Predicted residuals: calibration\n")
    w("Per algorithm and testbed, over every form and seed (50 training points): RMS of the "
      "predicted residual / RMS of the achieved true miss (target 0.67-1.5), and coverage: the "
      "share of test targets whose achieved miss is within 1, 2 and 3 times its predicted "
      "residual. The predicted residual is the expected (RMS) miss distance, so for an isotropic "
      "Gaussian miss the shares would be 61 %, 99.3 % and 100 %.\n")
    w("| algorithm | " + " | ".join(TESTBEDS) + " | coverage 1 / 2 / 3 σ (all) |")
    w("|---|" + "---|" * len(TESTBEDS) + "---|")
    for a in ALGORITHMS:
        cells, cover = [], [0, 0, 0]
        count = 0
        for t in TESTBEDS:
            p2, t2, n = 0.0, 0.0, 0
            for label, _, _ in FORMS:
                for s in seeds:
                    e = r[(t, label, s)]["static"]["algorithms"][a]["50"]
                    for p, m in zip(e["predicted_mm"], e["true_mm"]):
                        p2 += p * p
                        t2 += m * m
                        n += 1
                        for k in range(3):
                            cover[k] += m <= (k + 1) * p
            count += n
            cells.append(f"{math.sqrt(p2 / t2):.2f}")
        w(f"| {a} | " + " | ".join(cells) + " | " +
          " / ".join(f"{100 * c / count:.0f} %" for c in cover) + " |")
    within, total, worst = 0, 0, (0, "")
    for t in TESTBEDS:
        for label, _, _ in FORMS:
            for s in seeds:
                st = r[(t, label, s)]["static"]["algorithms"]
                chosen = min(ALGORITHMS, key=lambda a: st[a]["50"]["predicted_rms_mm"])
                best = min(st[a]["50"]["true_mean_mm"] for a in ALGORITHMS)
                ratio = st[chosen]["50"]["true_mean_mm"] / best
                within += ratio <= 1.25
                total += 1
                if ratio > worst[0]:
                    worst = (ratio, f"{t}, {label}, seed {s}: {chosen}")
    w(f"\nThe algorithm with the lowest predicted residual was truly within 1.25x of the best in "
      f"{within} of {total} data sets (worst {worst[0]:.2f}x: {worst[1]}).\n")

    # ---- online ---------------------------------------------------------------------------------
    online_algs = ["hips", "epec", "dhtune", "epec-interp", "joint"]
    w("### Online, every testbed (default forms, 50 training points)\n")
    w(f"{ONLINE_TARGETS} targets per seed; true miss (mm) per step, mean over targets and seeds. Each "
      "step executes on the truth with the trajectory generator's errors (10 % of moves), so each "
      "step has its own floor: the oracle's command for the same targets executed with the same "
      "noise (its first column). In brackets, step 3 (after two online steps) over that step's "
      "floor (target ≤ 1.5).\n")
    w("| testbed | floor per step | " + " | ".join(online_algs) + " |")
    w("|---|---|" + "---|" * len(online_algs))
    online_over, online_worse, online_total = [], [], 0
    for t in TESTBEDS:
        runs = [r[(t, FORMS[0][0], s)]["online"] for s in seeds]
        oracle = [sum((x["oracle"]["true_mm"][k] for x in runs), []) for k in range(4)]
        fl = [mean(v) for v in oracle]
        cells = []
        for a in online_algs:
            miss = [sum((x["online"][a]["50"]["true_mm"][k] for x in runs), []) for k in range(4)]
            steps = [mean(v) for v in miss]
            ratio = steps[2] / fl[2]
            cells.append(" → ".join(f"{x:.2f}" for x in steps) + f" ({ratio:.2f})")
            if ratio > 1.5:
                online_over.append(f"{t} {a} {ratio:.2f}")
            # Never worse step after step: each target's excess over the oracle at the same step,
            # compared with the previous step's, within two standard errors of the mean change.
            for k in range(1, 4):
                online_total += 1
                d = [(m1 - o1) - (m0 - o0) for m0, m1, o0, o1 in
                     zip(miss[k - 1], miss[k], oracle[k - 1], oracle[k])]
                se = statistics.stdev(d) / math.sqrt(len(d))
                if mean(d) > 2 * se:
                    online_worse.append(f"{t} {a} step {k} → {k + 1}: +{mean(d):.3f} mm (SE {se:.3f})")
        w(f"| {t} | " + " → ".join(f"{x:.2f}" for x in fl) + " | " + " | ".join(cells) + " |")
    w("")
    w(f"- **≤ 1.5x the floor after two online steps**: {len(TESTBEDS) * len(online_algs) - len(online_over)} "
      f"of {len(TESTBEDS) * len(online_algs)}" + (f"; over: {', '.join(online_over)}." if online_over else "."))
    w(f"- **Never worse step after step** (excess over the step's floor, within two standard "
      f"errors): {online_total - len(online_worse)} of {online_total} steps"
      + (":" if online_worse else "."))
    for x in online_worse:
        w(f"  - {x}")
    w("")
