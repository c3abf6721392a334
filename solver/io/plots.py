"""The figures a person looks at after a run: the case draws them (``Case.plots``), this module
saves them. matplotlib with the Agg backend: files only, no display."""
import matplotlib

matplotlib.use("Agg")  # must precede pyplot

import matplotlib.pyplot as plt  # noqa: E402


def make_figures(run, fields, profiles):
    """{png file name: Figure} of the run's case, from the fields.nc and profiles.nc Datasets."""
    return run.case.plots(fields, profiles, run)


def save_png(fig, path):
    try:
        fig.savefig(path, format="png", dpi=120)
    finally:
        plt.close(fig)
