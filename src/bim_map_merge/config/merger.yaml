# bim_map_merge merger defaults for a robot localized by AMCL (loaded by launch/merger.launch;
# override with params:=file.yaml). The library defaults (the literature's inverse sensor model)
# assume exact poses; AMCL's are off by ~0.05-0.1 m and, briefly, 0.3 m. Measured on the
# end-to-end scenario (tests/integration/e2e_scenario.test): with the library defaults the merger reported
# ~60 spurious changes along walls and split the pallet in two; with these, the pallet alone
# plus 0-4 small wall-face strips.
max_range: 8.0          # m: returns beyond only clear, up to max_clear_range (a 0.5 deg heading
max_clear_range: 8.0    #    error moves an 8 m hit by 7 cm, a 25 m one by 22 cm)
hit_margin: 0.15        # m: a return clears only up to 0.15 m before its end, so a beam ending just
                        #    behind a thin wall (the estimate a little off) does not erase it
bim_tolerance: 0.2      # m: hits this close to a BIM wall are that wall, seen from a pose a little off
merge_distance: 0.3     # m: evidence this close is one change (an obstacle's faces, seen at times)
min_misses: 10          # scans that must see through a BIM element before it is missing
# BIM classes never reported missing: doors (a closed leaf in the BIM is open on site all day)
# and furniture (drawn by its outline at the lidar's height, but a table or a chair is its legs
# there; on the duplex the coffee tables and the base cabinets' toe kicks came out as 6 missing
# elements of a site that matched its BIM exactly).
expected_open_classes: [door, furniture]
