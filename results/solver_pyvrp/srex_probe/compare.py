#!/usr/bin/env python3
"""HGS with SREX's repair by distance (binaries of d2510da) against the penalised repair (88fbe80,
branch srex-repair), same hour, same seeds: mean gap to PyVRP over all instances and over those whose
PyVRP tour the env accepts (check_ref_*.csv), and where the penalised repair is cheaper. Reads only
this folder's files."""
import csv, glob, os, statistics
here = os.path.dirname(os.path.abspath(__file__))
def rows(path): return {int(r['index']): r for r in csv.DictReader(open(path))}
print('| dataset | instances | distance: gap, all | penalised: gap, all | distance: gap, accepted refs | penalised: gap, accepted refs | penalised cheaper / dearer |')
print('|---|---|---|---|---|---|---|')
for dpath in sorted(glob.glob(os.path.join(here, '*_distance.csv'))):
    name = os.path.basename(dpath)[:-len('_distance.csv')]
    ppath = os.path.join(here, name + '_penalised.csv')
    if not os.path.exists(ppath): continue
    d, p, ref = rows(dpath), rows(ppath), rows(os.path.join(here, 'check_ref_' + name + '.csv'))
    idx = sorted(d)
    assert idx == sorted(p)
    m = statistics.mean
    acc = [i for i in idx if ref[i]['feasible'] == '1']
    gap = lambda r, i: float(r[i]['gap_pct'])
    acc_gap = lambda r, i: 100.0 * (float(r[i]['cost']) / float(ref[i]['cost']) - 1.0)
    cheaper = sum(float(p[i]['cost']) < float(d[i]['cost']) - 1e-6 for i in idx)
    dearer = sum(float(p[i]['cost']) > float(d[i]['cost']) + 1e-6 for i in idx)
    print(f'| {name.upper()} | {idx[0]}-{idx[-1]} ({len(idx)}; {len(acc)} refs accepted) | {m(gap(d,i) for i in idx):+.3f} % | {m(gap(p,i) for i in idx):+.3f} % | '
          f'{m(acc_gap(d,i) for i in acc):+.3f} % | {m(acc_gap(p,i) for i in acc):+.3f} % | {cheaper} / {dearer} |')
