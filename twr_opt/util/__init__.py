"""Small shared mechanisms below every layer: number checks, quadrature, progress callbacks."""

from .checks import check_integer, check_number
from .progress import Progress, quiet
from .quadrature import simpson_weights

__all__ = ["check_number", "check_integer", "simpson_weights", "Progress", "quiet"]
