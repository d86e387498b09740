// Results remembered per argument object: during a drag the unchanged controllers' results (and their series)
// are the same objects from answer to answer.

export function perObject<K extends object, V>(fn: (key: K) => V): (key: K) => V {
  const known = new WeakMap<K, V>();
  return (key) => {
    if (!known.has(key)) known.set(key, fn(key));
    return known.get(key)!;
  };
}
