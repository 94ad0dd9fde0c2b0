"""Type stubs of semfuse's C++ core (python/src/module.cpp)."""
from typing import Callable, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

ProgressCallback = Callable[[str, int, int], object]
Mesh = Tuple[npt.NDArray[np.float32], npt.NDArray[np.int32], Optional[npt.NDArray[np.uint8]]]
IntrinsicsLike = Union[Sequence[float], npt.ArrayLike, Dict[str, float]]

class IoError(OSError):
    """A file is missing, unreadable or malformed; the message names it."""

class ModelError(ValueError):
    """A checkpoint is not one, or does not fit the dataset (classes, sensors, features)."""

class Grid:
    """An axis-aligned voxel grid: voxel (i, j, k) has its centre at origin + voxel_size·(i, j, k)."""
    @property
    def origin(self) -> npt.NDArray[np.float64]: ...
    @property
    def voxel_size(self) -> float: ...
    @property
    def dims(self) -> Tuple[int, int, int]:
        """(nx, ny, nz)."""
    @property
    def shape(self) -> Tuple[int, int, int]:
        """(nz, ny, nx): the shape of every volume array."""
    def voxel_centers(self, ijk: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """World centres (N, 3) of (N, 3) voxel indices (i, j, k) = (x, y, z)."""

class LabelVolume:
    @property
    def grid(self) -> Grid: ...
    @property
    def labels(self) -> npt.NDArray[np.uint8]:
        """[z, y, x]: 0 … K−1 (free space K − 1), 255 unknown (read-only view)."""

class Frame:
    @property
    def depth(self) -> npt.NDArray[np.float32]:
        """[h, w] metres, 0 where invalid."""
    @property
    def labels(self) -> Optional[npt.NDArray[np.uint16]]: ...
    @property
    def intensity(self) -> Optional[npt.NDArray[np.uint8]]: ...
    @property
    def outlier_mask(self) -> Optional[npt.NDArray[np.uint8]]:
        """1 where the simulator injected an outlier (noisy-kinect)."""
    @property
    def pose(self) -> npt.NDArray[np.float64]:
        """4×4 camera-to-world (camera x right, y down, z forward)."""

class Sensor:
    @property
    def name(self) -> str: ...
    @property
    def model(self) -> str: ...
    @property
    def intrinsics(self) -> Dict[str, float]: ...
    @property
    def poses(self) -> npt.NDArray[np.float64]:
        """(N, 4, 4) camera-to-world."""
    def __len__(self) -> int: ...
    def frame(self, index: int) -> Frame: ...

class Dataset:
    def __init__(self, name: str = "arrays", classes: Optional[List[str]] = None) -> None:
        """An empty dataset to fill with add_sensor; classes (free space excluded) default ['occupied']."""
    def add_sensor(self, name: str, depth: npt.ArrayLike, intrinsics: IntrinsicsLike, poses: npt.ArrayLike,
                   labels: Optional[npt.ArrayLike] = None, probabilities: Optional[npt.ArrayLike] = None,
                   model: str = "real", frame_rate_hz: float = 30.0) -> None:
        """depth (N, h, w) float metres; intrinsics (fx, fy, cx, cy), 3×3 K or dict; poses (N, 4, 4)
        camera-to-world; labels (N, h, w) class indices (65535 unknown) or probabilities (N, h, w, K−1)."""
    def set_ground_truth(self, labels: npt.ArrayLike, origin: npt.ArrayLike, voxel_size: float,
                         visible: Optional[npt.ArrayLike] = None) -> None:
        """labels [z, y, x] uint8 (free K − 1, 255 unknown), voxel (0, 0, 0)'s centre at `origin`."""
    @property
    def name(self) -> str: ...
    @property
    def root(self) -> str: ...
    @property
    def classes(self) -> List[str]: ...
    @property
    def sensors(self) -> List[str]: ...
    def sensor(self, name: str) -> Sensor: ...
    @property
    def ground_truth(self) -> Optional[LabelVolume]: ...
    @property
    def visible(self) -> Optional[npt.NDArray[np.uint8]]:
        """[z, y, x]: 1 where a dense perfect trajectory sees the ground-truth voxel."""

def open_dataset(path: str, format: str = "auto") -> Dataset:
    """A dataset directory (native, 7-Scenes, TUM, ScanNet export, NYU) or a ScanNet .sens file."""

def simulate_room(seed: int = 0, index: int = 0, sensors: List[str] = ["perfect", "kinect"], frames: int = 100,
                  width: int = 320, height: int = 240, voxel_size: float = 0.05, visible: bool = True,
                  progress: Optional[ProgressCallback] = None) -> Dataset:
    """Room `index` of `semfuse simulate --seed SEED`, in memory, with ground truth."""

class Fusion:
    @property
    def grid(self) -> Grid: ...
    @property
    def classes(self) -> List[str]: ...
    @property
    def sensors(self) -> List[str]: ...
    @property
    def bounds_source(self) -> str: ...
    @property
    def tsdf(self) -> npt.NDArray[np.float32]:
        """[z, y, x] weight-averaged TSDF of all sensors (metres)."""
    @property
    def weight(self) -> npt.NDArray[np.float32]: ...
    @property
    def labels(self) -> npt.NDArray[np.uint8]:
        """[z, y, x] argmin of the data term, 255 where unobserved."""
    @property
    def data_term(self) -> npt.NDArray[np.float32]:
        """[z, y, x, K] uniform mean of the sensors' normalised data terms."""
    @property
    def observed(self) -> npt.NDArray[np.uint8]: ...
    def sensor_tsdf(self, sensor: str) -> npt.NDArray[np.float32]: ...
    def sensor_weight(self, sensor: str) -> npt.NDArray[np.float32]: ...
    def sensor_count(self, sensor: str) -> npt.NDArray[np.uint32]: ...
    def sensor_data_term(self, sensor: str) -> npt.NDArray[np.float32]: ...
    def sensor_features(self, sensor: str) -> npt.NDArray[np.float32]:
        """[z, y, x, 15] confidence features (fuse with features=True)."""
    def tsdf_mesh(self) -> Mesh: ...
    def class_meshes(self) -> Dict[str, Mesh]: ...

def fuse(dataset: Dataset, voxel_size: float = 0.05, sensors: Optional[List[str]] = None, frame_step: int = 1,
         bounds: Optional[Sequence[float]] = None, band: float = 2.0, max_depth: float = 0.0,
         features: bool = False, progress: Optional[ProgressCallback] = None) -> Fusion:
    """Every sensor (or `sensors`) into its own semantic TSDF volume on one grid, as `semfuse fuse`."""

class Reconstruction:
    @property
    def grid(self) -> Grid: ...
    @property
    def classes(self) -> List[str]: ...
    @property
    def labels(self) -> npt.NDArray[np.uint8]: ...
    @property
    def label_volume(self) -> LabelVolume: ...
    @property
    def probabilities(self) -> npt.NDArray[np.float32]:
        """[z, y, x, K]."""
    @property
    def confidences(self) -> Dict[str, npt.NDArray[np.float32]]:
        """Per-sensor confidences of a learned model; {} for a standard one."""
    @property
    def observed(self) -> npt.NDArray[np.uint8]: ...
    def class_meshes(self) -> Dict[str, Mesh]: ...

class Model:
    def __init__(self, path: str) -> None: ...
    @property
    def classes(self) -> List[str]: ...
    @property
    def sensors(self) -> List[str]: ...
    @property
    def fusion(self) -> str:
        """'standard' or 'learned'."""
    @property
    def voxel_size(self) -> float: ...
    @property
    def num_parameters(self) -> int: ...
    def reconstruct(self, dataset: Dataset, sensors: Optional[List[str]] = None, frame_step: int = 1,
                    weighting: str = "model", voxel_size: float = 0.0,
                    progress: Optional[ProgressCallback] = None) -> Reconstruction:
        """As `semfuse reconstruct`; weighting: model, inverse-variance, inverse-depth."""

def evaluate(result: Union[Reconstruction, Fusion], dataset: Dataset, threshold: float = 0.05,
             samples: int = 200000, seed: int = 0) -> dict:
    """The keys of `semfuse eval`'s metrics.json."""

def set_threads(n: int) -> None:
    """Compute threads of the networks (n <= 0: all cores)."""
