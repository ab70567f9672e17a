"""Python side of the ActionCache serving stack.

actioncache.client   PolicyClient: episodes and Predicts over gRPC, numpy in
                     and out
actioncache.export   a VLA's stages traced to the policy_server model contract
actioncache.v1       the generated protobuf messages and stubs (built from
                     proto/ into build/python; put that folder on PYTHONPATH
                     beside client/python)
"""
import pkgutil

# actioncache.v1 lives in the build tree: one package across both folders.
__path__ = pkgutil.extend_path(__path__, __name__)
