# Filled in by its issue; see ARCHITECTURE §4.
