"""The files: part.json, rig.json, plan.bin (docs/part-format.md, docs/rig-format.md, docs/plan-format.md) and their schemas."""
