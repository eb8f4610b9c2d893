"""Trains of trailers: where they break (:mod:`~ttwr_mj.studies.trains.onset`)."""
