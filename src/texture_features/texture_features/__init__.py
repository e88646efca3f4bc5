"""Tactile texture descriptors for BioTac sliding trials, live and offline.

The pure library behind the ``texture_features`` node: one descriptor core
(:mod:`texture_features.descriptors`) fed by the trial assembler (live and bag)
and by the dataset/CSV readers, so every path yields the same numbers.
"""
