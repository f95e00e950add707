"""The paper's ablation (M0..M4, Table 3) end to end: collect, train, open and closed loop, report.

    python -m experiments.paper_ablation.run study_dir=outputs/paper_ablation   (README.md)

Modules: ``run`` (the command and its stages), ``stages`` (per stage: is it done, its command),
``layout`` (where a study keeps what), ``record`` (study.json), ``paper`` (the paper's numbers),
``results`` (reading evaluation folders), ``tables`` and ``figures`` (the report's parts),
``report`` (report.md).
"""
