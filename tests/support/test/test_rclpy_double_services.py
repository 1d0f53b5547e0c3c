"""Services and clients: round trip through the executor, readiness, absence."""

from std_srvs.srv import SetBool, Trigger


def _serve(node):
    calls = []

    def handle(request, response):
        calls.append(request.data)
        response.success = request.data
        response.message = "on" if request.data else "off"
        return response

    node.create_service(SetBool, "~/enable", handle)
    return calls


def test_call_async_round_trip(make_node, rclpy_executor):
    server = make_node("server", namespace="/teleop")
    calls = _serve(server)
    client = make_node("caller").create_client(SetBool, "/teleop/server/enable")
    assert client.wait_for_service(timeout_sec=1.0)
    future = client.call_async(SetBool.Request(data=True))
    rclpy_executor.spin_until_future_complete(future, timeout_sec=5.0)
    assert future.done()
    assert (future.result().success, future.result().message) == (True, "on")
    assert calls == [True]


def test_service_callback_runs_only_when_spinning(make_node, spin_until):
    calls = _serve(make_node("server"))
    client = make_node("caller").create_client(SetBool, "/server/enable")
    future = client.call_async(SetBool.Request(data=False))
    assert calls == []
    assert spin_until(future.done)
    assert calls == [False]


def test_client_without_server_is_not_ready(make_node):
    client = make_node("caller").create_client(Trigger, "missing")
    assert not client.service_is_ready()
    assert not client.wait_for_service(timeout_sec=0.05)


def test_future_done_callback_sees_result(make_node, spin_until):
    server = make_node("server")
    server.create_service(
        Trigger, "reset", lambda req, res: Trigger.Response(success=True, message="reset")
    )
    client = make_node("caller").create_client(Trigger, "/reset")
    seen = []
    future = client.call_async(Trigger.Request())
    future.add_done_callback(lambda f: seen.append(f.result().message))
    assert spin_until(lambda: seen)
    assert seen == ["reset"]


def test_parameter_services_set_and_get_remotely(make_node, spin_until):
    from rcl_interfaces.srv import GetParameters, SetParameters
    from rclpy.parameter import Parameter

    node = make_node("we_filter", namespace="/teleop")
    node.declare_parameter("m_h", 0.5)
    caller = make_node("caller")
    setter = caller.create_client(SetParameters, "/teleop/we_filter/set_parameters")
    getter = caller.create_client(GetParameters, "/teleop/we_filter/get_parameters")
    assert setter.wait_for_service(timeout_sec=1.0)
    request = SetParameters.Request(
        parameters=[
            Parameter("m_h", value=0.75).to_parameter_msg(),
            Parameter("m_h", value=1).to_parameter_msg(),
        ]
    )
    set_future = setter.call_async(request)
    assert spin_until(set_future.done)
    assert [r.successful for r in set_future.result().results] == [True, False]
    get_future = getter.call_async(GetParameters.Request(names=["m_h"]))
    assert spin_until(get_future.done)
    assert get_future.result().values[0].double_value == 0.75


def test_list_parameters_names_declared_parameters(make_node):
    node = make_node("n")
    node.declare_parameter("limits.linear", 0.5)
    node.declare_parameter("mode", "we")
    result = node.list_parameters([], 0)
    assert {"limits.linear", "mode", "use_sim_time"} <= set(result.names)
    assert "limits" in result.prefixes
