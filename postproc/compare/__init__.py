"""``postproc compare``: runs or groups of runs side by side, each difference with its interval and a verdict."""
