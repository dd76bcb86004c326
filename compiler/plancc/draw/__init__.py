"""Pictures of parts, plans, transition graphs, shadows and simulated runs
(`plancc draw`, docs/pictures.md), drawn with matplotlib's Agg backend
without pyplot. One module per picture; common.py holds what they share."""
