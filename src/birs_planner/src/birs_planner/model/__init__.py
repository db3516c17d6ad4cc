"""The building model itself: rooms, doors, elements, passages, equipment, map changes, missions,
the planner's weights (model.building, model.elements, model.weights, model.equipment). No I/O: the readers and
writers are in :mod:`birs_planner.bim`, which also re-exports these names (``bim.Building``)."""
