# learner/nn is added from the top level (it is below the learners in the dependency order).
# Learner library and process: filled in by the in-process learning issue.
