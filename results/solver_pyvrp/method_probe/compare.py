#!/usr/bin/env python3
"""SISR against HGS on the same instances: mean gap to PyVRP over all of them and over those whose
PyVRP tour the env accepts (check_ref_*.csv, the env's own cost of that tour), and where each
method is cheaper. Reads only this folder's files: `compare.py` for the 5 s runs, `compare.py t20`
for the 20 s runs (their references' checks are this folder's); `compare.py ../mb_probe` for
another folder's runs, with the references' checks found there. `table` serves any two arms of a
probe (../srex_probe/compare.py)."""
import csv, glob, os, statistics, sys


def rows(path): return {int(r['index']): r for r in csv.DictReader(open(path))}


def table(here, first, second, label_first, label_second, fallback=None, count_second=False):
    """Prints the table of `<dataset>_<first>.csv` against `<dataset>_<second>.csv` in `here`; the
    references' checks from `here`, else from `fallback`. The last column counts where the first
    arm is cheaper and dearer (with count_second, the second arm)."""
    counted = label_second if count_second else label_first
    print(f'| dataset | instances | {label_first}: gap, all | {label_second}: gap, all | {label_first}: gap, accepted refs | '
          f'{label_second}: gap, accepted refs | {counted} cheaper / dearer |')
    print('|---|---|---|---|---|---|---|')
    for first_path in sorted(glob.glob(os.path.join(here, f'*_{first}.csv'))):
        name = os.path.basename(first_path)[:-len(f'_{first}.csv')]
        second_path = os.path.join(here, f'{name}_{second}.csv')
        if not os.path.exists(second_path): continue
        check = os.path.join(here, 'check_ref_' + name + '.csv')
        if not os.path.exists(check) and fallback: check = os.path.join(fallback, 'check_ref_' + name + '.csv')
        a, b, ref = rows(first_path), rows(second_path), rows(check)
        idx = sorted(a)
        assert idx == sorted(b)
        gap = lambda r, i: float(r[i]['gap_pct'])
        acc = [i for i in idx if ref[i]['feasible'] == '1']
        acc_gap = lambda r, i: 100.0 * (float(r[i]['cost']) / float(ref[i]['cost']) - 1.0)
        x, y = (b, a) if count_second else (a, b)
        cheaper = sum(float(x[i]['cost']) < float(y[i]['cost']) - 1e-6 for i in idx)
        dearer = sum(float(x[i]['cost']) > float(y[i]['cost']) + 1e-6 for i in idx)
        m = statistics.mean
        print(f'| {name.upper()} | {idx[0]}-{idx[-1]} ({len(idx)}; {len(acc)} refs accepted) | {m(gap(a,i) for i in idx):+.3f} % | {m(gap(b,i) for i in idx):+.3f} % | '
              f'{m(acc_gap(a,i) for i in acc):+.3f} % | {m(acc_gap(b,i) for i in acc):+.3f} % | {cheaper} / {dearer} |')


if __name__ == '__main__':
    folder = os.path.dirname(os.path.abspath(__file__))
    here = os.path.join(folder, sys.argv[1]) if len(sys.argv) > 1 else folder
    table(here, 'hgs', 'sisr', 'HGS', 'SISR', fallback=folder)
