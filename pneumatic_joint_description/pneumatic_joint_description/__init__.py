"""Joint profiles of the pneumatic joint stack: one YAML file per joint and their loader."""
