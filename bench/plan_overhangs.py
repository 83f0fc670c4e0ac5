#!/usr/bin/env python3
"""Overhang-aware planning against the mean elevation map ([B] §2.3.3) on a map folder: 40 goals drawn at random
among traversable cells 10-45 m from the start (with `under`: only cells under an overhang of clearance >= 1.5 m),
each planned alone with both terrains; prints how many each reached and the mean-map / overhang-aware length
ratio. Needs gdal_translate (Debian gdal-bin). Temporary files in /tmp/pp_*.

Usage: bench/plan_overhangs.py SIEVE MAPDIR SEED [under]
"""
import subprocess, json, random, sys, math
M = sys.argv[2]
S = sys.argv[1]
subprocess.run([S, '-q', 'export', M, '--to', 'raster', '-o', '/tmp/pp_r'], check=True)
pgm = open('/tmp/pp_r/traversability.pgm', 'rb').read()
head = pgm.split(b'\n', 3); w, h = map(int, head[1].split()); data = head[3]
y = open('/tmp/pp_r/traversability.yaml').read(); o = y.split('origin: [')[1].split(']')[0].split(',')
ox, oy = float(o[0]), float(o[1])
random.seed(int(sys.argv[3]))
subprocess.run(['gdal_translate', '-q', '-of', 'AAIGrid', '/tmp/pp_r/clearance.tif', '/tmp/pp_c.asc'], check=True)
rows = [l.split() for l in open('/tmp/pp_c.asc').read().splitlines()[6:]]
under = len(sys.argv) > 4
free = [(r, c) for r in range(h) for c in range(w) if data[r * w + c] == 254 and (not under or (rows[r][c] not in ('nan', '-nan') and float(rows[r][c]) >= 1.5))]
print('candidate cells', len(free))
ratios = []; both = 0; only_o = 0; only_m = 0; n = 0
while n < 40:
    r, c = random.choice(free)
    x, yy = ox + (c + 0.5) * 0.5, oy + (h - 1 - r + 0.5) * 0.5
    if math.hypot(x, yy) < 10 or math.hypot(x, yy) > 45: continue
    n += 1
    open('/tmp/pp_g.csv', 'w').write('%.2f,%.2f\n' % (x, yy))
    L = {}
    for t in ('overhang', 'mean-map'):
        subprocess.run([S, '-q', 'plan', M, '--goals', '/tmp/pp_g.csv', '--terrain', t, '-o', '/tmp/pp_' + t], check=True)
        j = json.load(open('/tmp/pp_' + t + '/plan.json'))
        L[t] = j['legs'][0]['length_m'] if j['legs'][0]['reached'] else None
    if L['overhang'] and L['mean-map']:
        both += 1; ratios.append(L['mean-map'] / L['overhang'])
    elif L['overhang']: only_o += 1
    elif L['mean-map']: only_m += 1
print('goals %d: reached by both %d, only overhang-aware %d, only mean-map %d' % (n, both, only_o, only_m))
if ratios:
    print('mean-map / overhang length: mean %.3f, max %.3f, shorter by overhang in %d of %d' % (sum(ratios)/len(ratios), max(ratios), sum(1 for q in ratios if q > 1.0001), len(ratios)))
