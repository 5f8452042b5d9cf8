"""GL passes: each a small object owning its program and render targets."""
from .direct import DirectPass
from .downsample import DownsamplePass
from .gbuffer import GBuffer, GBufferPass
from .shadowmap import ShadowMap, ShadowMapPass
from .subsample import SubsamplePass
from .upsample import UpsamplePass

__all__ = ["GBuffer", "GBufferPass", "ShadowMap", "ShadowMapPass", "DirectPass", "DownsamplePass",
           "SubsamplePass", "UpsamplePass"]
