from os import PathLike
from typing import Any, Dict, List, Sequence, Union

FILTERS: tuple
def log_files(folder: Union[str, PathLike[str]]) -> List[str]: ...
def trial_name(path: Union[str, PathLike[str]]) -> str: ...
def run_log(
    path: Union[str, PathLike[str]],
    filter: str = "default",
    offline: bool = False,
    no_mag: bool = False,
    mode: Union[str, None] = None,
    read_options: Union[Dict[str, Any], None] = None,
    **params: Any,
) -> Dict[str, Any]: ...
def map_logs(
    client: Any, paths: Union[str, PathLike[str], Sequence[Union[str, PathLike[str]]]], filter: str = "default", **options: Any
) -> List[Dict[str, Any]]: ...
