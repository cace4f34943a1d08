#!/usr/bin/env python3
"""SISR against HGS on the same instances: mean gap to PyVRP over all of them and over those whose
PyVRP tour the env accepts (check_ref_*.csv, the env's own cost of that tour), and where each
method is cheaper. Reads only this folder's files: `compare.py` for the 5 s runs, `compare.py t20`
for the 20 s runs (their references' checks are this folder's); `compare.py ../mb_probe` for
another folder's runs, with the references' checks found there."""
import csv, glob, os, statistics, sys
folder = os.path.dirname(os.path.abspath(__file__))
here = os.path.join(folder, sys.argv[1]) if len(sys.argv) > 1 else folder
def rows(path): return {int(r['index']): r for r in csv.DictReader(open(path))}
print('| dataset | instances | HGS: gap, all | SISR: gap, all | HGS: gap, accepted refs | SISR: gap, accepted refs | HGS cheaper / dearer |')
print('|---|---|---|---|---|---|---|')
for hgs_path in sorted(glob.glob(os.path.join(here, '*_hgs.csv'))):
    name = os.path.basename(hgs_path)[:-len('_hgs.csv')]
    sisr_path = os.path.join(here, name + '_sisr.csv')
    if not os.path.exists(sisr_path): continue
    check = os.path.join(here, 'check_ref_' + name + '.csv')
    if not os.path.exists(check): check = os.path.join(folder, 'check_ref_' + name + '.csv')
    h, s, ref = rows(hgs_path), rows(sisr_path), rows(check)
    idx = sorted(h)
    assert idx == sorted(s)
    gap = lambda r, i: float(r[i]['gap_pct'])
    acc = [i for i in idx if ref[i]['feasible'] == '1']
    acc_gap = lambda r, i: 100.0 * (float(r[i]['cost']) / float(ref[i]['cost']) - 1.0)
    cheaper = sum(float(h[i]['cost']) < float(s[i]['cost']) - 1e-6 for i in idx)
    dearer = sum(float(h[i]['cost']) > float(s[i]['cost']) + 1e-6 for i in idx)
    m = statistics.mean
    print(f'| {name.upper()} | {idx[0]}-{idx[-1]} ({len(idx)}; {len(acc)} refs accepted) | {m(gap(h,i) for i in idx):+.3f} % | {m(gap(s,i) for i in idx):+.3f} % | '
          f'{m(acc_gap(h,i) for i in acc):+.3f} % | {m(acc_gap(s,i) for i in acc):+.3f} % | {cheaper} / {dearer} |')
