"""Which rooms, in which order: the hypergraph and its weights (planning.hypergraph), the semantic
planner, the fleet's rules, missions, the planner server's building store and its date clock."""
