"""Experiment, recorder, report and demo of the pneumatic joint stack."""
