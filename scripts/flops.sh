#!/usr/bin/env bash
# The floating-point work of one closed-loop vehicle-step (controller step + 1 RK4 plant sub-step), counted by
# valgrind, not estimated (issue 13, item 5). Not part of CI; needs valgrind, objdump, python3 (no .venv).
#
# What runs: cpp/bench/flop_count.cpp (target quadform_flop_count, build/flops, Release but -O2
# -fno-tree-vectorize -DEIGEN_DONT_VECTORIZE: each double operation of the library is one scalar instruction)
# flies N = 3000 control periods (the 30 s of BM_ClosedLoopPerVehicle's run) of
#   ideal: TrackingController + Quadrotor::integrate, the default TrackingScenario (BM_ClosedLoopPerVehicle);
#   truth: the Vehicle with the whole truth world on (BM_ClosedLoopPerVehicleTruthWorld);
# and 0 periods (the set-up). Every count below is (count of N periods - count of 0) / N: per vehicle-step.
#
# What is counted:
#   1. callgrind --dump-instr=yes: how often each machine instruction executed, in the program and in every
#      library (libm's sin, cos, atan2, exp, log are executed floating-point work and are counted), mapped to
#      its mnemonic by objdump. FLOPs = add, sub, mul, div, sqrt (1 per double lane) and FMA (2 per lane).
#      Compares, min/max, int<->double conversions, rounding and the sign-mask logic (andpd/xorpd: abs, neg)
#      are listed beside, not counted as FLOPs. Ir = all instructions executed (the cross-check of the count).
#   2. lackey --detailed-counts=yes: VEX IR operations by result type. On amd64 scalar SSE2 arithmetic
#      (addsd, mulsd, divsd, sqrtsd, minsd) is translated to 128-bit lane-0 operations (Iop_Add64F0x2, ...)
#      and lands in the V128 row, with the sign-mask logic and the register-to-register movsd; the F64 row
#      holds only the FMAs (vfmadd 1 op, vfmsub 2, vfnmadd 3: their negations are F64 ops too), roundsd and
#      int->double conversions; compares (CmpF64) and double->int give integers and land in I32/I64 (each
#      checked on one-instruction loops). So neither row is the FLOP count: printed for the record, with the
#      F64 row predicted from the instruction count (they agree).
#   3. cachegrind: the cache lines one vehicle-step touches, from D1 and LL misses per vehicle-step when 2000
#      copies of the vehicle step in turn (each cold when its turn comes; LL simulated as 4 MB so that their
#      12 MB do not fit), and the misses per step of the single vehicle (its working set stays in L1).
# The counts per vehicle-step also go to out/bench/flops.json, which `quadform bench --flops-json` (and
# scripts/bench.sh, when the file is there) puts beside the measured times and the core's peaks.
set -euo pipefail
cd "$(dirname "$0")/.."
N=${FLOPS_PERIODS:-3000}
cmake -S . -B build/flops -G Ninja -DCMAKE_BUILD_TYPE=Release -DQUADFORM_BUILD_BENCHMARKS=ON \
  -DQUADFORM_BUILD_TESTS=OFF -DQUADFORM_BUILD_EXAMPLES=OFF >/dev/null
cmake --build build/flops --target quadform_flop_count >/dev/null
BIN=build/flops/cpp/bench/quadform_flop_count
OUT=build/flops/counts
mkdir -p "$OUT"

for mode in ideal truth; do
  for n in 0 "$N"; do
    valgrind --tool=callgrind --dump-instr=yes --compress-strings=no --compress-pos=no \
      --callgrind-out-file="$OUT/callgrind.$mode.$n" "$BIN" "$mode" "$n" >/dev/null 2>"$OUT/callgrind.$mode.$n.log"
    valgrind --tool=lackey --detailed-counts=yes "$BIN" "$mode" "$n" >/dev/null 2>"$OUT/lackey.$mode.$n.log"
    valgrind --tool=cachegrind --cache-sim=yes --cachegrind-out-file=/dev/null "$BIN" "$mode" "$n" \
      >/dev/null 2>"$OUT/cachegrind.$mode.$n.log"
  done
  for n in 1 3; do  # 2000 vehicles in turn: the 2 periods between 1 and 3 are 4000 cold vehicle-steps
    valgrind --tool=cachegrind --cache-sim=yes --LL=4194304,16,64 --cachegrind-out-file=/dev/null \
      "$BIN" "$mode" "$n" 2000 >/dev/null 2>"$OUT/cachegrind.$mode.$n.x2000.log"
  done
done
"$BIN" ideal 0 | head -1
"$BIN" truth 0 | head -1

python3 - "$OUT" "$N" out/bench/flops.json <<'EOF'
import collections, json, os, re, subprocess, sys
from pathlib import Path

out, n, json_out = sys.argv[1], int(sys.argv[2]), sys.argv[3]
counts = {}

def callgrind(path):
    """{(object, address): executions}, {(object, function): {address}} and {libm function: calls} of a
    callgrind --dump-instr file."""
    counts, fns, libm_calls = collections.Counter(), collections.defaultdict(set), collections.Counter()
    ob = fn = cob = cfn = None
    skip = False
    with open(path) as f:
        for line in f:
            if line.startswith("ob="):
                ob = line[3:].strip()
            elif line.startswith("fn="):
                fn = line[3:].strip()
            elif line.startswith("cob="):
                cob = line[4:].strip()
            elif line.startswith("cfn="):
                cfn = line[4:].strip()
            elif line.startswith("calls="):
                if "libm" in (cob or ob or "") and "libm" not in (ob or ""):
                    libm_calls[cfn] += int(line[6:].split()[0])
                cob = None
                skip = True  # the next cost line is the call's inclusive cost, not the instruction's
            elif line.startswith("0x"):
                if skip:
                    skip = False
                    continue
                parts = line.split()
                if len(parts) >= 3:
                    addr = int(parts[0], 16)
                    counts[(ob, addr)] += int(parts[2])
                    fns[(ob, fn)].add(addr)
    return counts, fns, libm_calls

_dis = {}
def disassembly(obj):
    """{address: (mnemonic, operands)} of an object file (objdump -d)."""
    if obj not in _dis:
        table = {}
        if os.path.isfile(obj):
            text = subprocess.run(["objdump", "-d", "--no-show-raw-insn", "-w", obj], capture_output=True,
                                  text=True, check=True).stdout
            for m in re.finditer(r"^\s*([0-9a-f]+):\t(\S+)[ \t]*(.*)$", text, re.M):
                table[int(m.group(1), 16)] = (m.group(2), m.group(3))
        _dis[obj] = table
    return _dis[obj]

def classify(mnem, ops):
    """(category, FLOPs) of one instruction (AT&T mnemonic)."""
    bits = 512 if "%zmm" in ops else 256 if "%ymm" in ops else 128
    m = mnem[1:] if mnem.startswith("v") else mnem
    def lanes(suffix):
        return {"sd": 1, "ss": 1, "pd": bits // 64, "ps": bits // 32}[suffix]
    def prec(suffix):
        return "double" if suffix in ("sd", "pd") else "single"
    r = re.fullmatch(r"f(?:n)?m(?:add|sub)(?:sub|add)?(?:132|213|231)(sd|ss|pd|ps)", m)
    if r:
        return f"fma ({prec(r.group(1))})", 2 * lanes(r.group(1))
    r = re.fullmatch(r"(add|sub|mul|div|sqrt|addsub|hadd|hsub)(sd|ss|pd|ps)", m)
    if r:
        kind = {"add": "add/sub", "sub": "add/sub", "addsub": "add/sub", "hadd": "add/sub", "hsub": "add/sub"}
        return f"{kind.get(r.group(1), r.group(1))} ({prec(r.group(2))})", lanes(r.group(2))
    if re.fullmatch(r"(min|max)(sd|ss|pd|ps)", m):
        return "min/max (not FLOPs)", 0
    if re.fullmatch(r"u?comis[sd]", m) or (re.fullmatch(r"cmp\w*(sd|ss|pd|ps)", m) and "%xmm" in ops):
        return "compare (not FLOPs)", 0
    if re.fullmatch(r"cvtt?\w*2(sd|pd)\w?", m):
        return "conversion to double (not FLOPs)", 0
    if m.startswith("cvt"):
        return "conversion from double (not FLOPs)", 0
    if re.fullmatch(r"round(sd|ss|pd|ps)", m):
        return "round (not FLOPs)", 0
    if re.fullmatch(r"(and|andn|or|xor)(pd|ps)", m):
        return "sign-mask logic andpd/xorpd (not FLOPs)", 0
    if re.fullmatch(r"f(add|sub|subr|mul|div|divr)p?|fsqrt|fsin|fcos|fsincos|fpatan|fptan|fyl2x|fyl2xp1|f2xm1"
                    r"|fscale|fprem1?", mnem):
        return "x87", 1
    return None, 0

def per_step(mode):
    c0, _, m0 = callgrind(f"{out}/callgrind.{mode}.0")
    cn, fns, mn = callgrind(f"{out}/callgrind.{mode}.{n}")
    cats, flops_by_obj, flops_by_fn = collections.Counter(), collections.Counter(), collections.Counter()
    other = collections.Counter()  # the other instructions on xmm/ymm registers: moves, shuffles, ...
    fn_of = {}
    for (ob, fn), addrs in fns.items():
        for a in addrs:
            fn_of[(ob, a)] = fn
    ir = 0
    for key in set(c0) | set(cn):
        d = cn.get(key, 0) - c0.get(key, 0)
        if d == 0:
            continue
        ir += d
        ob, addr = key
        ins = disassembly(ob).get(addr)
        if ins is None:
            continue
        cat, fl = classify(*ins)
        if cat is None:
            if "mm" in ins[1]:
                other[ins[0]] += d
            continue
        cats[cat] += d
        if ins[0].startswith("vfnm"):
            cats["negated fma"] += 2 * d  # lackey: NegF64 twice and the MAddF64
        elif ins[0].startswith("vfmsub"):
            cats["negated fma"] += d  # NegF64 and the MAddF64
        if fl:
            cats["FLOPs"] += d * fl
            flops_by_obj[os.path.basename(ob)] += d * fl
            flops_by_fn[fn_of.get(key, "?")] += d * fl
    calls = {f: (mn[f] - m0.get(f, 0)) / n for f in mn if mn[f] - m0.get(f, 0) >= n / 100}
    return ir, cats, flops_by_obj, flops_by_fn, other, calls

def lackey(path):
    rows, instrs = {}, None
    with open(path) as f:
        for line in f:
            r = re.match(r"==\d+==\s+(I1|I8|I16|I32|I64|I128|F32|F64|F128|V128|V256)\s+([\d,]+)\s+([\d,]+)\s+([\d,]+)",
                         line)
            if r:
                rows[r.group(1)] = [int(x.replace(",", "")) for x in r.groups()[1:]]
            r = re.search(r"guest instrs:\s+([\d,]+)", line)
            if r:
                instrs = int(r.group(1).replace(",", ""))
    return rows, instrs

def cachegrind(path):
    vals = {}
    with open(path) as f:
        for line in f:
            r = re.match(r"==\d+== (D1  misses|LLd misses|D   refs|I   refs):\s+([\d,]+)", line)
            if r:
                vals[r.group(1).split()[0]] = int(r.group(2).replace(",", ""))
    return vals

for mode in ("ideal", "truth"):
    ir, cats, by_obj, by_fn, other, calls = per_step(mode)
    print(f"\n== {mode}: per vehicle-step (({n} periods) - (0 periods)) / {n} ==")
    print(f"  FLOPs (double add/sub/mul/div/sqrt = 1, FMA = 2): {cats['FLOPs'] / n:10.1f}")
    for cat in sorted(c for c in cats if c not in ("FLOPs", "negated fma")):
        print(f"    {cat:44s} {cats[cat] / n:10.1f} instructions")
    print("  other instructions on xmm/ymm registers (top 8):",
          ", ".join(f"{m} {v / n:.1f}" for m, v in other.most_common(8)))
    print("  FLOPs by object:", ", ".join(f"{o} {v / n:.1f}" for o, v in by_obj.most_common()))
    print("  calls into libm:", ", ".join(f"{f} {c:.2f}" for f, c in sorted(calls.items(), key=lambda x: -x[1])))
    print("  FLOPs by function (top 10):")
    for f_, v in by_fn.most_common(10):
        print(f"    {v / n:8.1f}  {f_[:100]}")
    print(f"  instructions executed (callgrind Ir): {ir / n:10.1f}")
    l0, i0 = lackey(f"{out}/lackey.{mode}.0.log")
    ln, i_n = lackey(f"{out}/lackey.{mode}.{n}.log")
    print(f"  lackey: guest instructions {(i_n - i0) / n:.1f}; IR ALU ops by result type:",
          ", ".join(f"{t} {(ln[t][2] - l0[t][2]) / n:.1f}" for t in ("F64", "V128", "I32", "I64", "I1")
                    if t in ln))
    f64 = cats["fma (double)"] + cats["negated fma"] + cats["conversion to double (not FLOPs)"]
    print(f"          F64 predicted from the instructions (FMAs with their negations, int->double): {f64 / n:.1f};"
          " V128 holds the scalar add/sub/mul/div/sqrt with the lane logic and moves")
    c0 = cachegrind(f"{out}/cachegrind.{mode}.0.log")
    cn = cachegrind(f"{out}/cachegrind.{mode}.{n}.log")
    print(f"  cachegrind, one vehicle: data refs {(cn['D'] - c0['D']) / n:.1f}, D1 misses "
          f"{(cn['D1'] - c0['D1']) / n:.3f}, LL misses {(cn['LLd'] - c0['LLd']) / n:.3f} per step")
    a = cachegrind(f"{out}/cachegrind.{mode}.1.x2000.log")
    b = cachegrind(f"{out}/cachegrind.{mode}.3.x2000.log")
    steps = 2 * 2000
    d1, ll = (b["D1"] - a["D1"]) / steps, (b["LLd"] - a["LLd"]) / steps
    print(f"  cachegrind, 2000 vehicles in turn (cold): D1 misses {d1:.1f} ({64 * d1:.0f} B), LL misses {ll:.1f} "
          f"({64 * ll:.0f} B) per vehicle-step")
    libm = sum(v for o, v in by_obj.items() if "libm" in o)
    counts[mode] = {"flops": cats["FLOPs"] / n, "libm_flops": libm / n, "instructions": ir / n,
                    "cold_bytes": 64 * ll}

# For `quadform bench --flops-json` (scripts/bench.sh passes it when the file is there): the bound beside the time.
Path(json_out).parent.mkdir(parents=True, exist_ok=True)
Path(json_out).write_text(json.dumps({"periods": n, **counts}, indent=2) + "\n", encoding="utf-8")
print(f"\n(JSON: {json_out})")
EOF
