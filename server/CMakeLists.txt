# The policy server: the engine (no gRPC) and, later, the PolicyService.
add_subdirectory(engine)
