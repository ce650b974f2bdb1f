"""Running the course's notebooks outside JupyterLab: a kernel client that never misses a reply.

``jupyter nbconvert --execute`` (and the course's tools, through :func:`notebook_client`) run a
notebook with nbclient. With the stock client, a cell could wait for its whole timeout although
its reply had already arrived: nbclient answers the Output widget of a slider cell by sending on
the shell channel in the middle of the cell, jupyter_client sends through a synchronous copy of the
asyncio socket (``Session.send``), and that send uses up the socket's one "readable" signal, so the
pending asyncio wait for the reply is never woken (pyzmq's ``zmq.asyncio`` polls an edge-triggered
file descriptor). Reading the socket's events after each send makes pyzmq look again and wake the
wait. JupyterLab is not affected: there the server holds the sockets and the browser the widgets.

``python course.py setup`` points nbconvert at :class:`PromptKernelClient`
(``.venv/etc/jupyter/jupyter_nbconvert_config.json``).
"""

from __future__ import annotations

import zmq
from jupyter_client.asynchronous import AsyncKernelClient
from jupyter_client.channels import AsyncZMQSocketChannel
from traitlets import Type

#: The setting that makes nbconvert use this client (also written by ``python course.py setup``).
NBCONVERT_CONFIG = {"AsyncKernelManager": {"client_class": "imu_lab.notebook_client.PromptKernelClient"}}


class PromptChannel(AsyncZMQSocketChannel):
    """A channel whose sends leave a waiting receive able to wake up."""

    def send(self, msg) -> None:
        super().send(msg)
        if self.socket is not None and not self.socket.closed:
            self.socket.get(zmq.EVENTS)  # pyzmq re-checks the socket and wakes a wait whose message is there


class PromptKernelClient(AsyncKernelClient):
    """An asynchronous kernel client with :class:`PromptChannel` on every channel."""

    shell_channel_class = Type(PromptChannel)
    iopub_channel_class = Type(PromptChannel)
    stdin_channel_class = Type(PromptChannel)
    control_channel_class = Type(PromptChannel)


def notebook_client(nb, timeout: int = 300, cwd=None, **kwargs):
    """An ``nbclient.NotebookClient`` for ``nb`` (run in folder ``cwd``) with a :class:`PromptKernelClient`."""
    from jupyter_client.manager import AsyncKernelManager
    from nbclient import NotebookClient

    km = AsyncKernelManager(kernel_name="python3", client_class="imu_lab.notebook_client.PromptKernelClient")
    resources = {"metadata": {"path": str(cwd)}} if cwd is not None else {}
    return NotebookClient(nb, km=km, timeout=timeout, kernel_name="python3", resources=resources, **kwargs)
