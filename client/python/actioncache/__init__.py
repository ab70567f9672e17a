"""Python side of the ActionCache serving stack: turning a policy into a
model file that policy_server serves (actioncache.export)."""
