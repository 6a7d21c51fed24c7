"""Memory from residence times: the Khan-Morris drum's geometric bed law against exponential, heavy-tailed and tempered laws.

The figure lives in the package, :mod:`memdiff.figures.fig6_residence_times` (also drawn by `memdiff figures`);
this script runs it from a checkout. The study around it is `experiments/residence_times.py`.

Run:  python paper_figs/fig6_residence_times.py [--out DIR] [--format png|pdf] [--quick]
"""

from memdiff.figures.fig6_residence_times import main

if __name__ == "__main__":
    print(main())
