#!/usr/bin/env python3
"""Per-pass summary of an ncu --csv run of `orilla bench --steps 1 --warmup 1` (the last step's
kernels): time, DRAM bytes, achieved DRAM bandwidth, issue-slot use, occupancy, registers, and
the floor max(DRAM bytes / copy bandwidth, warp instructions / issue rate)."""
import csv, re, sys, json, collections
path, copy_gbs = sys.argv[1], float(sys.argv[2])
rows = list(csv.reader(open(path)))
hdr_i = next(i for i, r in enumerate(rows) if r and r[0] == 'ID')
hdr = rows[hdr_i]
col = {n: i for i, n in enumerate(hdr)}
kernels = collections.OrderedDict()
for r in rows[hdr_i + 1:]:
    if len(r) < len(hdr): continue
    k = kernels.setdefault(r[col['ID']], {'name': r[col['Kernel Name']], 'm': {}})
    v = r[col['Metric Value']].replace(',', '')
    try: k['m'][r[col['Metric Name']]] = (float(v), r[col['Metric Unit']])
    except ValueError: pass
def label(n):
    rules = [('computeDensity', {1: 'density (walk)', 2: 'density (wall term)'}),
             ('computeNonPressureForces', {1: 'non-pressure (walk)', 2: 'non-pressure (wall term)'}),
             ('computePressureForces', {1: 'pressure j-term', 2: 'pressure forces (walk)', 3: 'pressure forces (wall term)'}),
             ('solvePcisph', {1: 'pcisph init', 2: 'pcisph init', 3: 'pcisph predict', 4: 'pcisph predicted density (walk)',
                              5: 'pcisph correction, particles without a wall term',
                              6: 'pcisph correction, wall particles (their term)'})]
    for key, m in rules:
        if key in n:
            if 'reduceKernel' in n: return 'pcisph error (reduce)'
            # The wall kernels on lanes (sim/core/lanes.h): the pass's last kernel, the only
            # lambda(int, orilla::Lanes) of its function (nvcc numbers lambdas per signature).
            if 'OnLanesKernel' in n: return m[max(m)]
            # The lambda's number: ncu demangles it as "[lambda(int) (instance N)]" (the last
            # one in the name is the kernel's own), some tools as "lambda(int)#N".
            g = re.findall(r'\(instance (\d+)\)', n) or re.findall(r'lambda\(int\)#(\d+)', n)
            return m.get(int(g[-1]) if g else 1, key)
    if 'selectIndicesKernel' in n: return 'wall selection'
    if 'PereaCorderoModel' in n or 'PereaCordero' in n and 'parallelForKernel' in n: return 'Perea-Cordero restriction'
    if 'cub::' in n or 'DeviceRadixSort' in n or 'Onesweep' in n or 'RadixSort' in n: return 'grid sort (CUB)'
    if 'NeighborGrid' in n or 'setCellRanges' in n: return 'grid ranges'
    if 'gather' in n: return 'grid gather'
    if 'NeighborGrid::build' in n: return 'grid keys'
    m = re.search(r'orilla::(\w+)(<[^(]*)?\(', n.replace('void orilla::parallelForKernel<', '').replace('void orilla::reduceKernel<', ''))
    f = re.findall(r'orilla::([A-Za-z0-9_:]+)\(', n)
    return (f[0] if f else n[:60])
# the last step: from the last 'sortAndEvaluate' kernel (eval.position) on
names = [k['name'] for k in kernels.values()]
starts = [i for i, n in enumerate(names) if 'sortAndEvaluate' in n]
ks = list(kernels.values())[starts[-1]:] if starts else list(kernels.values())
agg = collections.OrderedDict()
sms = clock = None
for k in ks:
    m = k['m']
    def g(x, d=0.0): return m.get(x, (d, ''))[0]
    t = g('gpu__time_duration.sum')
    unit = m.get('gpu__time_duration.sum', (0, 'ns'))[1]
    t_s = t * {'ns': 1e-9, 'us': 1e-6, 'usecond': 1e-6, 'nsecond': 1e-9, 'ms': 1e-3, 'msecond': 1e-3}.get(unit, 1e-9)
    def bytes_(x):
        v, u = m.get(x, (0.0, 'byte'))
        return v * {'byte': 1, 'Kbyte': 1e3, 'Mbyte': 1e6, 'Gbyte': 1e9, 'KB': 1e3, 'MB': 1e6, 'GB': 1e9}.get(u, 1)
    b = bytes_('dram__bytes_read.sum') + bytes_('dram__bytes_write.sum')
    inst = g('smsp__inst_executed.sum')
    sms = g('device__attribute_multiprocessor_count', sms or 0) or sms
    cl = m.get('sm__cycles_elapsed.avg.per_second', (0, ''))
    clock_hz = cl[0] * {'cycle/second': 1, 'cycle/nsecond': 1e9, 'cycle/usecond': 1e6, 'Ghz': 1e9, 'Mhz': 1e6}.get(cl[1], 1)
    if clock_hz: clock = clock_hz
    a = agg.setdefault(label(k['name']), dict(n=0, t=0.0, b=0.0, inst=0.0, issue=0.0, occ=0.0, regs=0.0))
    a['n'] += 1; a['t'] += t_s; a['b'] += b; a['inst'] += inst
    a['issue'] += g('sm__inst_issued.avg.pct_of_peak_sustained_active') * t_s
    a['occ'] += g('sm__warps_active.avg.pct_of_peak_sustained_active') * t_s
    a['regs'] = max(a['regs'], g('launch__registers_per_thread'))
issue_rate = (sms or 132) * 4 * (clock or 1.98e9)
out = []
tot = dict(t=0.0, floor=0.0, b=0.0)
print(f"SMs {sms}, SM clock {clock/1e9 if clock else 0:.2f} GHz, issue rate {issue_rate:.3g} warp-inst/s, copy bandwidth {copy_gbs:.0f} GB/s")
print("| pass | kernels | ms | DRAM MB | GB/s | % of copy BW | issue slots busy % | occupancy % | regs | floor ms (bytes / inst) | measured / floor |")
print("|---|---|---|---|---|---|---|---|---|---|---|")
for name, a in sorted(agg.items(), key=lambda kv: -kv[1]['t']):
    fb = a['b'] / (copy_gbs * 1e9); fi = a['inst'] / issue_rate; floor = max(fb, fi)
    tot['t'] += a['t']; tot['floor'] += floor; tot['b'] += a['b']
    gbs = a['b'] / a['t'] / 1e9 if a['t'] else 0
    print(f"| {name} | {a['n']} | {a['t']*1e3:.3f} | {a['b']/1e6:.1f} | {gbs:.0f} | {100*gbs/copy_gbs:.1f} | {a['issue']/a['t'] if a['t'] else 0:.1f} | {a['occ']/a['t'] if a['t'] else 0:.1f} | {a['regs']:.0f} | {floor*1e3:.3f} ({fb*1e3:.3f} / {fi*1e3:.3f}) | {a['t']/floor if floor else 0:.1f} |")
print(f"| **step (kernels)** | {len(ks)} | **{tot['t']*1e3:.3f}** | {tot['b']/1e6:.1f} | | | | | | **{tot['floor']*1e3:.3f}** | {tot['t']/tot['floor'] if tot['floor'] else 0:.1f} |")
