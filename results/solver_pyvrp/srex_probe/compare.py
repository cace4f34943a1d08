#!/usr/bin/env python3
"""HGS with SREX's repair by distance (binaries of d2510da) against the penalised repair (88fbe80,
branch srex-repair), same hour, same seeds: mean gap to PyVRP over all instances and over those whose
PyVRP tour the env accepts (check_ref_*.csv), and where the penalised repair is cheaper. Reads only
this folder's files; the table is method_probe/compare.py's."""
import os, sys
here = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(here, '..', 'method_probe'))
from compare import table
table(here, 'distance', 'penalised', 'distance', 'penalised', count_second=True)
