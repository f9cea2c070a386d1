"""What the law survives, measured (docs/robustness.md). The modules, in the order
``rectform robustness`` uses them:

``grid``
    The ``--vary KEY=START:STOP:COUNT`` items and the scenario text at each level.
``curves``
    The plan (every controller at every level, N seeded runs), the runs on the
    comparison's process pool (resumable through ``runs.jsonl``), robustness.json.
``plot``
    robustness.png, the predicted latency margins marked on a latency axis.
``cli``
    ``rectform robustness``.
``measured``
    The measured latency margin: the zero crossing of fitted growth rates.
"""
