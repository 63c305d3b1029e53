"""Companion methods of the source papers as plug-ins of the one sampler (issue 30).

| name | paper | what it does |
|---|---|---|
| ``gpc`` / ``gpc-vls`` | 000 GPC | convex composition of two frozen policies' scores; VLS on top |
| ``hybrid`` / ``hybrid-vls`` | 001 HybridVLA | AR-head confidence > θ ⇒ average AR and diffusion chunks |
| ``fm-steer`` / ``vls-fm-select`` | 002 FM-Steer | Q(q, A) picks among N candidates, lite flow denoiser refines; Q as VLS's selector |
| ``resvla`` / ``resvla-vls`` | 004 ResVLA | flow from a regressed low-frequency DCT anchor; VLS on top |

Importing this package registers the names (``vls.methods.registry``); ``RunConfig.methods``
holds their options (``vls.methods.config``); ``python -m vls.methods.train`` trains the second
models on the play data.
"""

from vls.methods import fm_steer, gpc, hybrid, resvla  # noqa: F401  (register the plug-ins)
from vls.methods.config import FMSteerConfig, GPCConfig, HybridConfig, MethodsConfig, ResVLAConfig
from vls.methods.registry import PLUGINS, plugin_sampler, register_plugin

__all__ = ["PLUGINS", "FMSteerConfig", "GPCConfig", "HybridConfig", "MethodsConfig", "ResVLAConfig",
           "plugin_sampler", "register_plugin"]
