"""Bundled measured data: treadmill vGRF curves of the Walking Biomechanics Dataset.

The curves (mean and SD across 4 subjects, 8 legs, per speed; 101 points over
stance, in body weights) are compiled into the extension module, so they are there
wherever adsm is installed. Source: Fukuchi CA, Fukuchi RK, Duarte M (2018), *A
public dataset of overground and treadmill walking kinematics and kinetics in
healthy individuals*, PeerJ 6:e4640, doi:10.7717/peerj.4640. Licence CC BY 4.0:
credit the authors when you use them. Provenance and caveats: ``data/wbds/README.md``
in the source repository.

Examples
--------
>>> import adsm
>>> ref = adsm.datasets.wbds(1.25)
>>> ref.source, ref.mean_bw.shape
('wbds:1.25', (101,))
"""

from ._adsm import default_reference, wbds, wbds_csv

WBDS_SPEEDS = (1.0, 1.25, 1.5)
"""The speeds (m/s) at which a WBDS curve is bundled."""

__all__ = ["WBDS_SPEEDS", "default_reference", "wbds", "wbds_csv"]
