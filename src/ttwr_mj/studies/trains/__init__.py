"""Trains: the paper's robot pulling N copies of its trailer, each hitch with its own gear
(``docs/trains.md``; ``ttwr-mj trains``). The slip-free model of a chain is
``docs/model.md`` sections 9-10; this package holds the studies that carry the paper's
questions to trains, one module each: :mod:`~ttwr_mj.studies.trains.gears` (the optimal gear
per hitch and the last trailer's offset against N) and :mod:`~ttwr_mj.studies.trains.onset`
(where trains break: the onset of slip against N).
"""
