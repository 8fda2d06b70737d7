"""The lifecycle (managed) node every node of the stack is, and its shared parameter group.

A ROS 2 managed node (``rclpy.lifecycle``), as a ros2_control controller is: the constructor
declares the parameters; ``configure`` loads what the node needs (profile, gains, tables) and
checks it; ``activate`` starts its driver; ``deactivate`` stops it (the controller brings the
valves to zero flow and ends the run); ``cleanup`` forgets the configuration. A subclass
implements those four hooks. The entities a hook creates (publishers, subscriptions,
services, timers, action servers) belong to its state: those of ``activate`` are destroyed after
``deactivate``, those of ``configure`` after ``cleanup``, so an inactive node takes no
messages and a cleaned-up one offers nothing.

A hook that fails is logged and answered as a failed transition (the node stays in the state
it was in), never with a dead node. A transition the current state does not have (activate
while unconfigured, an unknown id) is answered ``success: false`` at once, as by label.
Unless the ``managed`` parameter says to wait for a lifecycle manager, ``node_main.run_node``
configures and activates the node itself.
"""

from __future__ import annotations

import traceback
from functools import cache

from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.lifecycle import Node as LifecycleNode
from rclpy.lifecycle import State, TransitionCallbackReturn

from pneumatic_joint_runtime.parameter_schema import ParameterSchema, package_schema
from pneumatic_joint_runtime.ros_parameters import misspelt_overrides

#: The parameter that makes a node wait for a lifecycle manager.
MANAGED = "managed"


@cache
def managed_node_parameters() -> ParameterSchema:
    """The shared group ``managed_node``, for the schemas of the lifecycle nodes."""
    return package_schema("pneumatic_joint_runtime", "params/managed_node_parameters.yaml")


def _entities(node) -> set:
    return {*node.publishers, *node.subscriptions, *node.services, *node.timers,
            *node.clients, *node.waitables}


class ManagedNode(LifecycleNode):
    """A lifecycle node whose subclass implements ``configure``/``activate``/``deactivate``.

    ``CONFIG_ERRORS``: the exceptions of a bad configuration (a bad profile, gains file or
    learning law); ``configure`` raising one fails the transition with its message, kept in
    :attr:`configure_error`. Any other exception of a hook fails it with a logged traceback.

    Attributes:
        configured: The node is configured (inactive or active).
        active: The node is in the active state.
        finalized: The node was shut down (a lifecycle shutdown transition): its process ends.
        configure_error: Why the last configure failed (None: it did not).
    """

    CONFIG_ERRORS: tuple[type[BaseException], ...] = (ValueError,)

    def __init__(self, node_name: str, **kwargs) -> None:
        super().__init__(node_name, **kwargs)
        self.configured = False
        self.active = False
        self.finalized = False
        self.configure_error: str | None = None
        self._owned: dict[str, set] = {"configure": set(), "activate": set()}
        # rclpy answers an invalid transition by label, but one by id raises in the service
        # callback, which then sends no answer: the caller would wait for good.
        change_state = self._service_change_state
        change_state.callback = self._answering_invalid_transitions(change_state.callback)

    def _answering_invalid_transitions(self, change_state):
        def answered(request, response):
            try:
                return change_state(request, response)
            except _rclpy.RCLError as exc:
                self.get_logger().warning(f"transition {request.transition.id} "
                                          f"refused: {str(exc).splitlines()[0]}")
                response.success = False
                return response
        return answered

    # --- the hooks of a subclass --------------------------------------------------------------
    def configure(self) -> None:
        """Load and check the configuration; create the node's interfaces."""

    def activate(self) -> None:
        """Start working (the driver)."""

    def deactivate(self) -> None:
        """Stop working, leaving the system in its safe state."""

    def cleanup(self) -> None:
        """Forget the configuration."""

    # --- rclpy's transition callbacks ---------------------------------------------------------
    def on_configure(self, state: State) -> TransitionCallbackReturn:
        self.configure_error = None
        try:
            result = self._run_owning("configure", self.configure)
        except self.CONFIG_ERRORS as exc:
            self.configure_error = str(exc)
            self.get_logger().error(f"configure failed: {exc}")
            return TransitionCallbackReturn.FAILURE
        self.configured = result == TransitionCallbackReturn.SUCCESS
        if self.configured:  # every parameter is declared now, the gains' too
            for warning in misspelt_overrides(self):
                self.get_logger().warning(warning)
        return result

    def on_activate(self, state: State) -> TransitionCallbackReturn:
        result = self._run_owning("activate", self.activate)
        self.active = result == TransitionCallbackReturn.SUCCESS
        return result

    def on_deactivate(self, state: State) -> TransitionCallbackReturn:
        self.active = False
        return self._leave("deactivate", self.deactivate, "activate")

    def on_cleanup(self, state: State) -> TransitionCallbackReturn:
        self.configured = False
        return self._leave("cleanup", self.cleanup, "configure")

    def on_shutdown(self, state: State) -> TransitionCallbackReturn:
        """From any state: deactivate an active node, clean up a configured one."""
        results = []
        if self.active:
            results.append(self.on_deactivate(state))
        if self.configured:
            results.append(self.on_cleanup(state))
        self.finalized = True
        failed = [r for r in results if r != TransitionCallbackReturn.SUCCESS]
        return failed[0] if failed else TransitionCallbackReturn.SUCCESS

    def on_error(self, state: State) -> TransitionCallbackReturn:
        self.get_logger().error(f"lifecycle error in state {state.label}")
        return TransitionCallbackReturn.SUCCESS

    # --- helpers ------------------------------------------------------------------------------
    def _leave(self, hook: str, function, entered: str) -> TransitionCallbackReturn:
        """Run ``function``, then destroy the entities that the hook ``entered`` created."""
        result = self._guarded(hook, function)
        self._destroy(entered)
        return result

    def _run_owning(self, hook: str, function) -> TransitionCallbackReturn:
        """Run ``function``; the entities it creates are the state's (destroyed if it fails)."""
        before = _entities(self)
        result = TransitionCallbackReturn.FAILURE  # also when a configuration error is raised
        try:
            result = self._guarded(hook, function, reraise=self.CONFIG_ERRORS)
        finally:
            self._owned[hook] |= _entities(self) - before
            if result != TransitionCallbackReturn.SUCCESS:
                self._destroy(hook)
        return result

    def _guarded(self, hook: str, function, reraise=()) -> TransitionCallbackReturn:
        try:
            function()
        except reraise:
            raise
        except Exception:
            self.get_logger().error(f"{hook} failed:\n{traceback.format_exc().rstrip()}")
            return TransitionCallbackReturn.FAILURE
        return TransitionCallbackReturn.SUCCESS

    def _destroy(self, hook: str) -> None:
        for entity in self._owned[hook]:
            if entity in set(self.waitables):  # an action server: it removes itself
                entity.destroy()
                continue
            for destroy in (self.destroy_publisher, self.destroy_subscription,
                            self.destroy_service, self.destroy_timer, self.destroy_client):
                if destroy(entity):
                    break
        self._owned[hook] = set()
