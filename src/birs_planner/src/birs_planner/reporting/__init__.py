"""What the stack hands to people: mission reports, findings exports (as-found IFC, BCF), rviz
markers and screenshots."""
