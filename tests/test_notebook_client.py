"""The notebook client of imu_lab.notebook_client: a reply that arrives before a send is not waited out.

The scene of the stall, made deterministic: a wait for the kernel's reply is pending, the reply
reaches the client's socket while the event loop is busy, and then the client sends (as nbclient
does for an Output widget in the middle of a slider cell).
"""

import asyncio
import importlib.util
import time
from pathlib import Path

import zmq
import zmq.asyncio
from jupyter_client.channels import AsyncZMQSocketChannel
from jupyter_client.session import Session

from imu_lab import notebook_client

ROOT = Path(__file__).resolve().parent.parent


async def _reply_then_send(channel_class, timeout: float = 3.0) -> float:
    """Seconds the pending wait takes to see a reply that is already there."""
    ctx = zmq.asyncio.Context()
    server = ctx.socket(zmq.ROUTER)
    port = server.bind_to_random_port("tcp://127.0.0.1")
    client = ctx.socket(zmq.DEALER)
    client.connect(f"tcp://127.0.0.1:{port}")
    session = Session(key=b"")
    channel = channel_class(client, session)
    try:
        channel.send(session.msg("kernel_info_request"))
        ident, *_ = await asyncio.wait_for(server.recv_multipart(), 10)
        wait = asyncio.ensure_future(channel.get_msg(timeout=timeout))
        await asyncio.sleep(0.2)  # the wait is registered with the event loop
        session.send(zmq.Socket.shadow(server.underlying), "kernel_info_reply", {}, ident=[ident])
        time.sleep(0.3)  # the loop is busy; meanwhile the reply reaches the client's socket
        channel.send(session.msg("comm_msg"))  # a send in the middle of the wait
        t0 = time.perf_counter()
        await wait
        return time.perf_counter() - t0
    finally:
        client.close(0)
        server.close(0)
        ctx.term()


def test_the_course_client_sees_a_reply_that_came_before_a_send():
    assert asyncio.run(_reply_then_send(notebook_client.PromptChannel)) < 0.5


def test_the_stock_client_still_waits_it_out():
    # Why the course's client exists. If this fails, jupyter_client no longer loses the wake-up, and
    # imu_lab/notebook_client.py with the nbconvert setting of course.py can go.
    assert asyncio.run(_reply_then_send(AsyncZMQSocketChannel, timeout=2.0)) > 1.0


def test_course_setup_configures_nbconvert_with_that_client():
    spec = importlib.util.spec_from_file_location("course", ROOT / "course.py")
    course = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(course)
    assert course.NBCONVERT_CONFIG == notebook_client.NBCONVERT_CONFIG
    cls = course.NBCONVERT_CONFIG["AsyncKernelManager"]["client_class"]
    assert cls == f"{notebook_client.__name__}.{notebook_client.PromptKernelClient.__name__}"
