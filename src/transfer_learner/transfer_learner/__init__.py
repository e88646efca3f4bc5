"""Tactile transfer learning: LS-SVM priors, Multi-KT prior selection, online PA.

The modules are a pure numpy/scipy library; the ROS node only hosts
:class:`transfer_learner.learner.TransferLearner`.
"""
